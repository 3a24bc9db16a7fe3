"""``setup-assist hook``: changed files -> the config packages they are in."""

from __future__ import annotations

from setup_assist.cli import main
from setup_assist.commands.hook import package_root, packages_of


def _pkg(root, name, marker=".setup_assistant"):
    d = root / name
    (d / "config").mkdir(parents=True)
    (d / marker).write_text("x\n")
    return d


def test_files_map_to_their_package_roots_once(tmp_path):
    a = _pkg(tmp_path / "src", "a_moveit_config")
    b = _pkg(tmp_path / "src", "b_moveit_config", marker="package.xml")
    (a / "config" / "a.srdf").write_text("")
    files = [a / "config" / "a.srdf", a / "package.xml", b / "config" / "kinematics.yaml", tmp_path / "README.md"]
    assert packages_of([str(f) for f in files]) == [a, b]
    assert package_root(tmp_path / "README.md") is None
    # package.xml without config/ is a description package, not a config package
    (tmp_path / "desc").mkdir()
    (tmp_path / "desc" / "package.xml").write_text("")
    assert package_root(tmp_path / "desc" / "urdf.xacro") is None


def test_no_package_among_the_files_exits_0(tmp_path, capsys):
    (tmp_path / "README.md").write_text("")
    assert main(["hook", "--run", "validate", str(tmp_path / "README.md")]) == 0
    assert main(["hook", "--run", "audit", str(tmp_path / "README.md")]) == 0
    assert "no MoveIt config package among the 1 file(s)" in capsys.readouterr().out


def test_broken_package_fails_the_validate_hook(tmp_path, capsys):
    pkg = _pkg(tmp_path, "x_moveit_config")
    (pkg / ".setup_assistant").write_text("moveit_setup_assistant_config: [\n")  # YAML that does not parse
    assert main(["hook", "--run", "validate", str(pkg / ".setup_assistant")]) == 1
    assert "yaml-parse" in capsys.readouterr().out


def test_documented_local_hooks_match_the_hooks_file():
    """docs/validate-ci.md's ``repo: local`` snippet has the entry and files of .pre-commit-hooks.yaml."""
    import re
    from pathlib import Path

    import yaml

    repo = Path(__file__).resolve().parents[1]
    hooks = {h["id"]: h for h in yaml.safe_load((repo / ".pre-commit-hooks.yaml").read_text())}
    blocks = re.findall(r"```yaml\n(.*?)```", (repo / "docs" / "validate-ci.md").read_text(), re.S)
    (local,) = [yaml.safe_load(b) for b in blocks if "repo: local" in b]
    documented = {h["id"]: h for h in local["repos"][0]["hooks"]}
    assert documented.keys() == hooks.keys()
    for hid, h in hooks.items():
        for key in ("entry", "files", "require_serial"):
            assert documented[hid][key] == h[key], (hid, key)


def test_github_format_refuses_json_on_stdout(tmp_path, capsys):
    pkg = _pkg(tmp_path, "x_moveit_config")
    rc = main(["validate", str(pkg), "--no-dynamic", "--format", "github", "--json", "-"])
    assert rc == 2 and "give --json a file" in capsys.readouterr().err
