// Progressive enhancement only: the page is complete without this script.
(function () {
  "use strict";
  document.documentElement.classList.add("js");
  // numeric cells carry data-v (empty when there is no value: sorted last); others sort by text
  function key(td) {
    var v = td.getAttribute("data-v");
    if (v !== null) { var x = parseFloat(v); return isFinite(x) ? [0, x] : [2, 0]; }
    return [1, td.textContent.trim().toLowerCase()];
  }
  // cells without a value stay last in both directions
  function cmp(a, b, asc) {
    if (a[0] !== b[0]) return a[0] - b[0];
    var c = a[1] < b[1] ? -1 : a[1] > b[1] ? 1 : 0;
    return asc ? c : -c;
  }
  document.querySelectorAll("table.sortable").forEach(function (table) {
    var heads = table.tHead.rows[0].cells;
    Array.prototype.forEach.call(heads, function (th, col) {
      th.addEventListener("click", function () {
        var asc = th.getAttribute("aria-sort") !== "ascending";
        Array.prototype.forEach.call(heads, function (h) { h.removeAttribute("aria-sort"); });
        th.setAttribute("aria-sort", asc ? "ascending" : "descending");
        var body = table.tBodies[0];
        var rows = Array.prototype.slice.call(body.rows);
        rows.forEach(function (r, k) { r._k = k; });
        rows.sort(function (a, b) {
          return cmp(key(a.cells[col]), key(b.cells[col]), asc) || a._k - b._k;
        });
        rows.forEach(function (r) { body.appendChild(r); });
      });
    });
  });
  var box = document.getElementById("pair-filter");
  var only = document.getElementById("pair-only-attention");
  var table = document.getElementById("pairs-table");
  function filter() {
    var q = box.value.trim().toLowerCase();
    var shown = 0;
    Array.prototype.forEach.call(table.tBodies[0].rows, function (r) {
      var ok = (!q || r.textContent.toLowerCase().indexOf(q) >= 0) && (!only.checked || !r.classList.contains("s-ok"));
      r.style.display = ok ? "" : "none";
      if (ok) shown++;
    });
    document.getElementById("pair-count").textContent = shown + " shown";
  }
  if (box && only && table) { box.addEventListener("input", filter); only.addEventListener("change", filter); }
  // hovering a cell highlights its row and column labels
  var svg = document.getElementById("matrix-svg");
  if (svg) {
    var labels = svg.querySelectorAll("text.row-label, text.col-label");
    svg.addEventListener("mouseover", function (e) {
      var r = e.target.closest ? e.target.closest("rect.cell") : null;
      labels.forEach(function (t) {
        var on = r && (t.textContent === r.getAttribute("data-link1") || t.textContent === r.getAttribute("data-link2"));
        t.classList.toggle("hl", !!on);
      });
    });
  }
})();
