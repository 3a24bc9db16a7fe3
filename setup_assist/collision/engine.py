"""The vectorized pair evaluator shared by the collision matrix and the checker.

Given a batch of configurations and a set of *active* body pairs, :class:`Engine` decides for
every (sample, pair) cell whether the pair is in collision, in four tiers:

1. batch forward kinematics (numpy, one Python loop over joints, none over samples);
2. bounding spheres of every shape, all cells at once: a cell whose spheres are apart is free;
3. an oriented-box separating-axis test (15 axes, numpy, float32 with a rounding allowance:
   :func:`~setup_assist.collision.soa3.boxes_apart32`) on the cells the spheres left;
4. cached separating axes (:mod:`.axiscache`): for each shape pair, axes the narrow phase found in earlier batches
   (in shape A's frame, with the relative pose each was found at); every cached axis is bounded
   in O(1) (two matrix products per shape pair), and the best one of a cell the bound leaves is
   tested exactly with B's support function (numpy). This clears most cells of pairs that are
   close by construction but never touch (a gripper finger and its palm);
5. the backend's exact narrow phase on what is left, one call per shape pair, in sample order,
   skipping the rest of a body pair once one of its shape pairs collides.

Tiers 2-4 only clear cells they *prove* separated (with the pair's margin), so the result is
exactly the backend's answer for every cell, whatever the axis cache holds. The narrow phase
also returns the distance of the free cells it checks (GJK's distance for convex shapes, a
lower bound for meshes), which gives the "closest distance seen" statistic for free.

The axis cache (:meth:`Engine.set_axes`) is an input: the matrix computation fixes it per round
so that results are reproducible; a checker lets the engine learn online (``learn=True``).

Bodies are the robot's links (FK order, :attr:`RobotModel.link_names`) followed by fixed world
bodies (identity pose; a world object's pose is its shape's origin).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations

import numpy as np

from setup_assist.collision.axiscache import AxisCache, merge_axis_tables
from setup_assist.collision.backends import CONTACT_TOLERANCE, Backend, make_backend
from setup_assist.collision.fk import SoaKinematics, as_batch
from setup_assist.collision.shapes import Shape, polytope_shape
from setup_assist.collision.soa3 import boxes_apart32, mat_mat, mat_vec, matT_mat, matT_vec
from setup_assist.model.kinematics import Kinematics


@dataclass(frozen=True, slots=True)
class ChunkStats:
    """Per active pair results of one batch.

    Attributes:
        collisions: ``(n_active,) int64`` samples in collision.
        first: ``(n_active,) int64`` index of the first sample in collision, -1 if none.
        min_bound: ``(n_active,) float`` smallest distance [m] the narrow phase measured for the
            pair (inf when no sample reached it; 0 when the pair collided).
        axes: New separating-axis entries found by the narrow phase: ``{shape pair: (keys (k, 12),
            axes (k, 3))}`` (see :meth:`Engine.set_axes`).
    """

    collisions: np.ndarray
    first: np.ndarray
    min_bound: np.ndarray
    axes: dict = field(default_factory=dict)


@dataclass(slots=True)
class _Call:
    """What one :meth:`Engine.evaluate` call accumulates across its slices."""

    k: int
    want_bounds: bool
    G: np.ndarray | None = None
    axes: dict = field(default_factory=dict)  # shape pair -> new unit axes, in cell order
    keys: dict = field(default_factory=dict)  # shape pair -> key blocks of those axes

    def __post_init__(self) -> None:
        self.G = np.full(self.k, np.inf) if self.want_bounds else None


@dataclass(frozen=True, slots=True)
class _CellTable:
    """The active shape pairs of a call: global index, active slot, shapes and margin of each."""

    sp: np.ndarray
    slot: np.ndarray
    a: np.ndarray
    b: np.ndarray
    marg: np.ndarray


class Engine:
    """Evaluate body pairs for batches of configurations.

    Args:
        kin: Forward kinematics of the robot.
        shapes: Every shape (robot and world).
        shape_body: ``(n_shapes,) int`` body index of each shape.
        pairs: ``(n_pairs, 2) int`` body index pairs to evaluate.
        margins: ``(n_pairs,) float`` distance [m] below which a pair counts as colliding.
        backend: The narrow phase.
        n_world: Number of world bodies after the ``kin.link_names`` bodies.
        learn: Add the axes the narrow phase finds to the cache after every call (checkers);
            the matrix computation keeps it fixed within a round instead.
        fk: Structure-of-arrays kinematics of the same robot (faster); default: transpose
            ``kin.forward``'s output.
    """

    #: Axis-cache capacity per shape pair, and new entries kept per shape pair per call.
    AXES_PER_PAIR = 64
    AXES_PER_CALL = 12
    #: Cells (sample x shape pair) the sphere tier of one slice holds, and cells the later tiers
    #: take at a time: a call's working memory is bounded by these, whatever the batch size
    #: (about 20 bytes per slice cell and 1 KB per block cell; ``benchmarks/bench_memory.py``).
    SLICE_CELLS = 1 << 21
    BLOCK_CELLS = 1 << 16

    def __init__(
        self,
        kin: Kinematics,
        shapes: list[Shape],
        shape_body: np.ndarray,
        pairs: np.ndarray,
        margins: np.ndarray,
        backend: Backend,
        n_world: int = 0,
        *,
        learn: bool = False,
        fk: SoaKinematics | None = None,
    ) -> None:
        # constructor inputs: what pickling sends (a Dask worker rebuilds the library geometry)
        self._init_args = (kin, list(shapes), shape_body, pairs, margins, backend.name, n_world, learn, fk)
        self._round_token = None
        self.kin = kin
        self.fk = fk
        self.shapes = list(shapes)
        self.backend = backend
        self.n_links = len(kin.link_names)
        self.n_world = n_world
        self.shape_body = np.asarray(shape_body, dtype=np.int64)
        self.pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
        self.margins = np.asarray(margins, dtype=np.float64).reshape(-1)
        self.geoms = [backend.make(s) for s in self.shapes]
        # triangle meshes give the narrow phase no separating axis; their hulls (built on demand)
        # do, whenever the hulls are apart: that is how mesh pairs feed the axis cache
        self._hull_geoms: dict[int, object] = {}
        # shape data in the body frame
        Org = np.stack([s.origin for s in shapes]) if shapes else np.zeros((0, 4, 4))
        self._OR = np.ascontiguousarray(Org[:, :3, :3])
        self._Ot = np.ascontiguousarray(Org[:, :3, 3])
        c = np.array([s.sphere_center for s in shapes]).reshape(-1, 3)
        self._sc = np.einsum("sij,sj->si", self._OR, c) + self._Ot if shapes else np.zeros((0, 3))
        self._sr = np.array([s.sphere_radius for s in shapes], dtype=np.float64)
        B = Org @ np.stack([s.box_pose for s in shapes]) if shapes else np.zeros((0, 4, 4))
        self._BR = np.ascontiguousarray(B[:, :3, :3])
        self._Bt = np.ascontiguousarray(B[:, :3, 3])
        self._bh = np.array([s.box_half for s in shapes], dtype=np.float64).reshape(-1, 3)
        self._BRs = np.ascontiguousarray(self._BR.transpose(1, 2, 0))  # (3, 3, n_shapes)
        # the box tier runs in float32 (soa3.boxes_apart32): box frames, centres, half extents
        self._BRs32 = self._BRs.astype(np.float32)
        self._Bt32 = np.ascontiguousarray(self._Bt.T, dtype=np.float32)  # (3, n_shapes)
        self._bh32 = np.ascontiguousarray(self._bh.T, dtype=np.float32)
        self._ORs = np.ascontiguousarray(self._OR.transpose(1, 2, 0))
        # shape pairs of every body pair, in CSR order (each body's shapes in index order, A's
        # outer, B's inner); vectorised: a 2,000-link chain has 2 million body pairs
        self._spa, self._spb, self._spp, self._sp_start = _shape_pair_table(self.shape_body, self.pairs)
        self._sp_margin = self.margins[self._spp] if len(self._spp) else np.zeros(0)
        self._world_eye = np.broadcast_to(np.eye(4), (n_world, 4, 4))
        # key scale: a rotation error moves B's points by up to |dR| * reach
        self._reach = np.array([float(np.linalg.norm(s.sphere_center)) + s.sphere_radius for s in shapes])
        self.learn = learn
        self.collect_axes = False  # return new axes in ChunkStats (matrix computation)
        self.last_new_axes: dict = {}
        #: cells seen by each tier so far: [all, after spheres, after boxes, after axes (narrow phase)]
        self.tier_counts = np.zeros(4, dtype=np.int64)
        self._cache = AxisCache(
            self.shapes,
            self._spa,
            self._spb,
            self._reach,
            self._sr,
            np.array([s.sphere_center for s in shapes], dtype=np.float64).reshape(-1, 3),
        )
        self._axis_ok = np.array([s.kind not in ("sphere",) for s in shapes], dtype=bool)
        self._mesh_ids = frozenset(i for i, s in enumerate(shapes) if s.kind == "mesh")

    def __reduce__(self):
        """Pickle as the constructor inputs (shapes, kinematics, pairs): backend geometry is rebuilt."""
        kin, shapes, shape_body, pairs, margins, backend, n_world, learn, fk = self._init_args
        return (_rebuild_engine, (kin, shapes, shape_body, pairs, margins, backend, n_world, learn, fk))

    # ------------------------------------------------------------------------------------
    def axes(self) -> dict[int, tuple[np.ndarray, np.ndarray]]:
        """The axis cache: ``{shape pair: (keys (k, 12), axes (k, 3))}`` (see :mod:`.axiscache`)."""
        return self._cache.axes()

    def set_axes(self, table: dict[int, tuple[np.ndarray, np.ndarray]]) -> None:
        """Replace the separating-axis cache (shape-pair index → keys and unit axes in A's frame)."""
        self._cache.set_axes(table)

    def merge_axes(self, new: dict[int, tuple[np.ndarray, np.ndarray]]) -> None:
        """Add entries to the cache while there is room (:attr:`AXES_PER_PAIR` per shape pair)."""
        self._cache.merge_axes(new, self.AXES_PER_PAIR)

    @property
    def _axes(self) -> dict:
        """The cache's prepared entries by shape pair (read-only view for tests)."""
        return self._cache._axes

    @property
    def axis_counts(self) -> np.ndarray:
        """``[tested, cleared by the O(1) bound, by exact support]`` cells of the axis tier so far."""
        return self._cache.axis_counts

    # ------------------------------------------------------------------------------------
    @property
    def n_pairs(self) -> int:
        """Number of body pairs."""
        return len(self.pairs)

    def body_poses(self, q: np.ndarray) -> np.ndarray:
        """``(n, n_bodies, 4, 4)``: link poses from FK, then identity for world bodies."""
        T = self.kin.forward(as_batch(q, self.kin.n_dof))
        if self.n_world:
            T = np.concatenate([T, np.broadcast_to(self._world_eye, (T.shape[0], self.n_world, 4, 4))], axis=1)
        return T

    def soa_poses(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Body poses as ``R (3, 3, n_bodies, n)`` and ``t (3, n_bodies, n)`` (world bodies: identity)."""
        q = as_batch(q, self.kin.n_dof)
        if self.fk is not None:
            R, t = self.fk.forward(q)
        else:
            T = self.kin.forward(q)
            R = np.ascontiguousarray(T[:, :, :3, :3].transpose(2, 3, 1, 0))
            t = np.ascontiguousarray(T[:, :, :3, 3].transpose(2, 1, 0))
        if self.n_world:
            n = q.shape[0]
            Rw = np.zeros((3, 3, self.n_world, n))
            for i in range(3):
                Rw[i, i] = 1.0
            R = np.concatenate([R, Rw], axis=2)
            t = np.concatenate([t, np.zeros((3, self.n_world, n))], axis=1)
        return R, t

    def shape_poses(self, T: np.ndarray, shape_ids: np.ndarray) -> np.ndarray:
        """World poses ``(n, k, 4, 4)`` of shapes ``shape_ids`` given body poses ``T``."""
        org = np.zeros((len(shape_ids), 4, 4))
        org[:, :3, :3] = self._OR[shape_ids]
        org[:, :3, 3] = self._Ot[shape_ids]
        org[:, 3, 3] = 1.0
        return T[:, self.shape_body[shape_ids]] @ org

    def shape_pairs_of(self, active: np.ndarray) -> np.ndarray:
        """Shape-pair indices of the body pairs ``active``."""
        return self._active_shape_pairs(np.asarray(active, dtype=np.int64))[0]

    def _active_shape_pairs(self, active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Indices into the shape-pair table of the active body pairs, and each one's active slot."""
        starts, ends = self._sp_start[active], self._sp_start[active + 1]
        lens = ends - starts
        if lens.sum() == 0:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        slot = np.repeat(np.arange(len(active)), lens)
        offs = np.arange(lens.sum()) - np.repeat(np.cumsum(lens) - lens, lens)
        return starts[slot] + offs, slot

    # ------------------------------------------------------------------------------------
    def evaluate(
        self,
        q: np.ndarray,
        active: np.ndarray | None = None,
        *,
        want_bounds: bool = False,
        any_only: bool = False,
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Collision status of the active pairs for every sample.

        Args:
            q: ``(n, n_dof)`` configurations.
            active: ``(k,) int`` body-pair indices to evaluate (default: all).
            want_bounds: Also return, per pair, the smallest distance the narrow phase measured.
            any_only: Stop each sample at its first colliding pair; returns ``(n,)`` bools.

        Returns:
            ``(hits, bounds)``: ``hits`` is ``(n, k) bool`` (``(n,)`` with ``any_only``);
            ``bounds`` is ``(k,) float``: per active pair, the smallest distance [m] the narrow
            phase measured over the samples (0 if it collided, inf if no sample reached the
            narrow phase), or None.
        """
        q = as_batch(q, self.kin.n_dof)
        active = np.arange(self.n_pairs) if active is None else np.asarray(active, dtype=np.int64)
        hits = np.zeros(q.shape[0] if any_only else (q.shape[0], len(active)), dtype=bool)
        call = _Call(len(active), want_bounds)
        for lo, _hi, h in self._slices(q, active, any_only, call):
            # only the hits: the pages of a large all-free answer stay untouched (lazily zero)
            nz = np.nonzero(h)
            if len(nz[0]):
                hits[(nz[0] + lo, *nz[1:])] = True
        self._finish(call)
        return hits, call.G

    def slice_samples(self, n_cells: int) -> int:
        """Samples one slice of :meth:`evaluate` takes for ``n_cells`` shape pairs (at least 1)."""
        return max(1, self.SLICE_CELLS // max(1, int(n_cells)))

    def _slices(self, q: np.ndarray, active: np.ndarray, any_only: bool, call: _Call):
        """Evaluate ``q`` in slices of samples (and, above :attr:`SLICE_CELLS` shape pairs, of
        pairs); yield ``(lo, hi, hits of samples lo:hi)`` after each sample slice.

        The cells reach every tier in the order an unsliced call visits them (sample-major, then
        shape pair), the axis cache stays fixed during the call, and the per-call axis quota is
        counted across slices: results, bounds and new axes equal those of one whole batch.
        """
        n, k = q.shape[0], len(active)
        self.last_new_axes = {}
        sp, slot = self._active_shape_pairs(active)
        cells = len(sp)
        if n == 0 or cells == 0:
            yield 0, n, np.zeros(n if any_only else (n, k), dtype=bool)
            return
        # FK once for the whole batch: only O(links x batch), and exactly the poses of a whole call
        R, t = self.soa_poses(q)  # (3, 3, bodies, n), (3, bodies, n)
        a, b = self._spa[sp], self._spb[sp]
        marg = self._sp_margin[sp]
        used, inv = np.unique(np.concatenate([a, b]), return_inverse=True)
        ia, ib = inv[:cells], inv[cells:]
        bu = self.shape_body[used]
        sc_used = self._sc[used].T[:, :, None]
        thr = (self._sr[a] + self._sr[b] + marg + 1e-5).astype(np.float32)
        thr2 = (thr * thr)[:, None]
        tab = _CellTable(sp, slot, a, b, marg)
        step_n = self.slice_samples(cells)
        step_p = min(cells, self.SLICE_CELLS)
        for lo in range(0, n, step_n):
            hi = min(n, lo + step_n)
            ns = hi - lo
            Rs = np.ascontiguousarray(R[..., lo:hi])
            ts = np.ascontiguousarray(t[..., lo:hi])
            hs = np.zeros(ns if any_only else (ns, k), dtype=bool)
            # --- tier 2: bounding spheres, every cell ----------------------------------------
            # float32 halves the memory traffic of this, the widest tier; the 10 µm slack on the
            # radii covers its rounding (~1e-7 relative) for robots up to kilometres across
            Rs32 = ts32 = None  # the box tier's float32 copy, made once a cell gets past the spheres
            cw = (mat_vec(Rs[:, :, bu], sc_used) + ts[:, bu]).astype(np.float32)  # (3, used, ns)
            for plo in range(0, cells, step_p):
                phi = min(cells, plo + step_p)
                dist2 = None
                for c in range(3):  # one component at a time: 3 float32 temporaries per cell, not 9
                    dc = cw[c, ia[plo:phi]] - cw[c, ib[plo:phi]]
                    dist2 = dc * dc if dist2 is None else dist2 + dc * dc
                near = (dist2 <= thr2[plo:phi]).T  # (ns, cells): sample-major order below
                del dist2, dc
                ni, ki = np.nonzero(near)
                self.tier_counts[0] += near.size
                self.tier_counts[1] += len(ni)
                del near
                if plo:
                    ki += plo
                if len(ni) and Rs32 is None:
                    Rs32, ts32 = Rs.astype(np.float32), ts.astype(np.float32)
                for blo in range(0, len(ni), self.BLOCK_CELLS):
                    bhi = blo + self.BLOCK_CELLS
                    self._narrow(Rs, ts, Rs32, ts32, ni[blo:bhi], ki[blo:bhi], tab, hs, any_only, call)
            yield lo, hi, hs

    def _narrow(
        self,
        Rs: np.ndarray,
        ts: np.ndarray,
        Rs32: np.ndarray,
        ts32: np.ndarray,
        ni: np.ndarray,
        ki: np.ndarray,
        tab: _CellTable,
        hits: np.ndarray,
        any_only: bool,
        call: _Call,
    ) -> None:
        """Tiers 3-5 on cells ``(ni sample of the slice, ki index into tab)``, in their order.

        ``Rs``/``ts``: the slice's link poses; ``Rs32``/``ts32`` their float32 copy (box tier).
        """
        if len(ni) == 0:
            return
        n = Rs.shape[-1]
        marg, G = tab.marg, call.G
        # --- tier 3: oriented boxes (separating axis theorem), float32 -----------------------
        sa, sb = tab.a[ki], tab.b[ki]
        # gathers through flat indices and np.take: 3x faster than 2-axis fancy indexing
        fa, fb = self.shape_body[sa] * n + ni, self.shape_body[sb] * n + ni
        sep = self._boxes_apart(Rs32, ts32, fa, fb, sa, sb, marg[ki])
        keep = ~sep
        self.tier_counts[2] += int(keep.sum())
        kept = np.flatnonzero(keep)
        ni, ki, sa, sb, fa, fb = ni[kept], ki[kept], sa[kept], sb[kept], fa[kept], fb[kept]
        if len(ni) == 0:
            return
        # --- relative pose of shape b in shape a's frame (float64 from here on) ------------
        Rf, tf = Rs.reshape(3, 3, -1), ts.reshape(3, -1)
        Ra_link, Rb_link = np.take(Rf, fa, axis=2), np.take(Rf, fb, axis=2)  # (3, 3, m)
        SaR = mat_mat(Ra_link, np.take(self._ORs, sa, axis=2))
        SbR = mat_mat(Rb_link, np.take(self._ORs, sb, axis=2))
        Sat = mat_vec(Ra_link, self._Ot[sa].T) + np.take(tf, fa, axis=1)
        Sbt = mat_vec(Rb_link, self._Ot[sb].T) + np.take(tf, fb, axis=1)
        del Ra_link, Rb_link
        Rrel = np.ascontiguousarray(matT_mat(SaR, SbR).transpose(2, 0, 1))  # (m, 3, 3)
        trel = np.ascontiguousarray(matT_vec(SaR, Sbt - Sat).T)  # (m, 3)
        del SaR, SbR, Sat, Sbt
        spg = tab.sp[ki]  # global shape-pair index of each cell
        # --- tier 4: cached separating axes ------------------------------------------------
        if self._cache:
            clear, _ = self._cache.test(spg, sb, Rrel, trel, marg[ki])
            if clear.any():
                keep = ~clear
                ni, ki, sa, sb, spg = ni[keep], ki[keep], sa[keep], sb[keep], spg[keep]
                Rrel, trel = Rrel[keep], trel[keep]
        # --- tier 5: exact narrow phase -----------------------------------------------------
        collect = self.learn or self.collect_axes
        new_axes = call.axes
        pending: dict[int, list[int]] = {}  # this block's new entries: shape pair -> cells
        collide = self.backend.collide_rel
        last_axis = self.backend.last_axis
        geoms = self.geoms
        slot_l = tab.slot[ki].tolist()
        ni_l, sa_l, sb_l, spg_l = ni.tolist(), sa.tolist(), sb.tolist(), spg.tolist()
        marg_l = marg[ki].tolist()
        cap = self.AXES_PER_CALL
        axis_ok = self._axis_ok
        is_mesh = self._mesh_ids
        self.tier_counts[3] += len(ni_l)
        for c in range(len(ni_l)):
            s, p = ni_l[c], slot_l[c]
            if any_only:
                if hits[s]:
                    continue
            elif hits[s, p]:
                continue
            hit, lb = collide(geoms[sa_l[c]], geoms[sb_l[c]], Rrel[c], trel[c], marg_l[c])
            if hit:
                if any_only:
                    hits[s] = True
                else:
                    hits[s, p] = True
                    if G is not None:
                        G[p] = 0.0
                continue
            if G is not None and lb < G[p]:
                G[p] = lb
            if collect and axis_ok[sa_l[c]] and axis_ok[sb_l[c]]:
                lst = new_axes.setdefault(spg_l[c], [])
                if len(lst) < cap:
                    x, y = sa_l[c], sb_l[c]
                    if x in is_mesh or y in is_mesh:  # ask the hulls for an axis
                        if collide(self._hull_geom(x), self._hull_geom(y), Rrel[c], trel[c], marg_l[c])[0]:
                            continue
                    u = last_axis()
                    if u is not None:
                        lst.append(u)
                        pending.setdefault(spg_l[c], []).append(c)
        for g, cs in pending.items():  # keys now, while this block's relative poses exist
            idx = np.array(cs, dtype=np.int64)
            call.keys.setdefault(g, []).append(self._cache.keys(g, Rrel[idx], trel[idx]))

    def _boxes_apart(
        self,
        Rs32: np.ndarray,
        ts32: np.ndarray,
        fa: np.ndarray,
        fb: np.ndarray,
        sa: np.ndarray,
        sb: np.ndarray,
        marg: np.ndarray,
    ) -> np.ndarray:
        """Tier 3: ``(m,) bool``, True where the boxes of shapes ``sa``/``sb`` (grown by ``marg``)
        are proven apart; ``fa``/``fb`` index the slice's flattened float32 link poses."""
        Rf, tf = Rs32.reshape(3, 3, -1), ts32.reshape(3, -1)
        return boxes_apart32(
            np.take(Rf, fa, axis=2),
            np.take(tf, fa, axis=1),
            np.take(self._BRs32, sa, axis=2),
            np.take(self._Bt32, sa, axis=1),
            np.take(self._bh32, sa, axis=1) + marg.astype(np.float32),
            np.take(Rf, fb, axis=2),
            np.take(tf, fb, axis=1),
            np.take(self._BRs32, sb, axis=2),
            np.take(self._Bt32, sb, axis=1),
            np.take(self._bh32, sb, axis=1),
        )

    def _finish(self, call: _Call) -> None:
        """The call's new axes as a table (learnt into the cache when :attr:`learn`)."""
        table = {}
        for g, lst in call.axes.items():
            if lst:
                table[g] = (np.vstack(call.keys[g]), np.array(lst))
        if self.learn and table:
            self.merge_axes(table)
        self.last_new_axes = table

    def _hull_geom(self, i: int) -> object:
        """The backend geometry of shape ``i``'s convex hull (the shape itself unless a mesh)."""
        if i not in self._mesh_ids:
            return self.geoms[i]
        g = self._hull_geoms.get(i)
        if g is None:
            from setup_assist.geometry.hull import convex_hull

            s = self.shapes[i]
            h = convex_hull(s.support)
            g = self.backend.make(
                polytope_shape(s.body, s.element, s.piece, s.label, "convex", h.vertices, h.faces, s.origin)
            )
            self._hull_geoms[i] = g
        return g

    def chunk_stats(self, q: np.ndarray, active: np.ndarray) -> ChunkStats:
        """Counts, first hit and closest-approach bound per active pair over the batch ``q``.

        Folds slice by slice: memory stays O(pairs x slice), never O(pairs x batch).
        """
        q = as_batch(q, self.kin.n_dof)
        active = np.asarray(active, dtype=np.int64)
        k = len(active)
        count = np.zeros(k, np.int64)
        first = np.full(k, -1, np.int64)
        call = _Call(k, True)
        for lo, _hi, h in self._slices(q, active, False, call):
            c = h.sum(axis=0).astype(np.int64)
            new = np.flatnonzero((first < 0) & (c > 0))
            if len(new):
                first[new] = lo + h[:, new].argmax(axis=0)
            count += c
        self._finish(call)
        assert call.G is not None
        mb = np.where(count > 0, 0.0, call.G)
        return ChunkStats(count, first, mb, self.last_new_axes)


def engine_for_links(
    model, shapes: list[Shape], backend: Backend, *, learn: bool = False
) -> tuple[Engine, list[tuple[str, str]]]:
    """The engine over every pair of the links that have shapes, and those pairs (names sorted,
    ``(a, b)`` with ``a < b``, in sorted order), with :data:`CONTACT_TOLERANCE` as margin."""
    kin = Kinematics.from_model(model)
    link_idx = {n: i for i, n in enumerate(kin.link_names)}
    pairs = list(combinations(sorted({s.body for s in shapes}), 2))
    engine = Engine(
        kin,
        shapes,
        np.array([link_idx[s.body] for s in shapes], dtype=np.int64),
        np.array([(link_idx[a], link_idx[b]) for a, b in pairs], dtype=np.int64).reshape(-1, 2),
        np.full(len(pairs), CONTACT_TOLERANCE),
        backend,
        learn=learn,
        fk=SoaKinematics.from_model(model, kin),
    )
    return engine, pairs


def _shape_pair_table(shape_body: np.ndarray, pairs: np.ndarray) -> tuple[np.ndarray, ...]:
    """``(shape a, shape b, owning body pair)`` of every shape pair, and each body pair's start."""
    n_bodies = int(max(shape_body.max(initial=-1), pairs.max(initial=-1))) + 1
    order = np.argsort(shape_body, kind="stable")  # shapes grouped by body, index order within
    count = np.bincount(shape_body, minlength=n_bodies).astype(np.int64)
    first = np.cumsum(count) - count
    pi, pj = pairs[:, 0], pairs[:, 1]
    lens = count[pi] * count[pj]
    start = np.concatenate([[0], np.cumsum(lens)]).astype(np.int64)
    owner = np.repeat(np.arange(len(pairs), dtype=np.int64), lens)
    offs = np.arange(int(start[-1]), dtype=np.int64) - start[:-1][owner]
    nb = count[pj][owner]
    sa = order[first[pi][owner] + offs // np.maximum(nb, 1)].astype(np.int64)
    sb = order[first[pj][owner] + offs % np.maximum(nb, 1)].astype(np.int64)
    return sa, sb, owner, start


def _rebuild_engine(kin, shapes, shape_body, pairs, margins, backend, n_world, learn, fk) -> Engine:
    return Engine(kin, shapes, shape_body, pairs, margins, make_backend(backend), n_world, learn=learn, fk=fk)


__all__ = ["ChunkStats", "Engine", "engine_for_links", "merge_axis_tables"]
