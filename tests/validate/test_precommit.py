"""The hooks of .pre-commit-hooks.yaml, run by the real pre-commit in a temporary git repository:
a clean commit passes, a commit that breaks the SRDF fails with the findings in the output.

The hooks come from this checkout's .pre-commit-hooks.yaml (id, entry, files, require_serial as
written) in a ``repo: local`` configuration with ``language: unsupported`` (pre-commit's name for
``system``): setup-assist from PATH, so pre-commit builds no environment and needs no network.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.erd


def _git(repo: Path, *args: str, env: dict) -> subprocess.CompletedProcess:
    return subprocess.run(["git", *args], cwd=repo, env=env, capture_output=True, text=True, timeout=300)


@pytest.fixture()
def hook_repo(gen_panda, tmp_path):
    """A git repository holding the generated panda package, with the hooks installed."""
    pytest.importorskip("pre_commit")
    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    src, paths = gen_panda
    repo = tmp_path / "description_repo"
    shutil.copytree(src, repo / "src" / "panda_moveit_config")
    (repo / "README.md").write_text("robot description\n")
    hooks = yaml.safe_load((REPO / ".pre-commit-hooks.yaml").read_text(encoding="utf-8"))
    assert [h["id"] for h in hooks] == ["setup-assist-validate", "setup-assist-audit"]
    args = [x for p in paths for x in ("--package-path", str(p))]
    local = [{**h, "language": "unsupported", "args": args} for h in hooks]
    (repo / ".pre-commit-config.yaml").write_text(yaml.safe_dump({"repos": [{"repo": "local", "hooks": local}]}))
    bindir = str(Path(sys.executable).parent)
    env = {
        **os.environ,
        "PATH": bindir + os.pathsep + os.environ.get("PATH", ""),
        "PRE_COMMIT_HOME": str(tmp_path / "pre-commit-home"),
        "GIT_CONFIG_GLOBAL": str(tmp_path / "gitconfig"),
        "GIT_CONFIG_NOSYSTEM": "1",
        "NO_COLOR": "1",
    }
    (tmp_path / "gitconfig").write_text(
        "[user]\n\tname = t\n\temail = t@example.invalid\n[init]\n\tdefaultBranch = main\n"
    )
    assert _git(repo, "init", "-q", env=env).returncode == 0
    r = subprocess.run(
        [sys.executable, "-m", "pre_commit", "install"], cwd=repo, env=env, capture_output=True, text=True, timeout=300
    )
    assert r.returncode == 0, r.stdout + r.stderr
    return repo, env


def test_clean_commit_passes_and_a_broken_srdf_fails_with_the_finding(hook_repo):
    repo, env = hook_repo
    _git(repo, "add", "-A", env=env)
    r = _git(repo, "commit", "-m", "the generated package", env=env)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert "setup-assist validate (MoveIt config packages)" in out and "setup-assist audit" in out
    assert out.count("Passed") == 2, out

    # a commit that touches no package file skips both hooks
    (repo / "README.md").write_text("robot description, v2\n")
    _git(repo, "add", "-A", env=env)
    r = _git(repo, "commit", "-m", "readme", env=env)
    assert r.returncode == 0 and (r.stdout + r.stderr).count("Skipped") == 2, r.stdout + r.stderr

    # break the SRDF: a chain to a link the URDF lacks (validate) and a Never entry for a pair that collides (audit)
    srdf = repo / "src" / "panda_moveit_config" / "config" / "panda.srdf"
    text = srdf.read_text()
    text = text.replace('tip_link="panda_link8"', 'tip_link="panda_link88"')
    text = text.replace(
        "</robot>", '    <disable_collisions link1="panda_link0" link2="panda_link6" reason="Never"/>\n</robot>'
    )
    srdf.write_text(text)
    lines = text.splitlines()
    group_line = next(i for i, s in enumerate(lines) if '<group name="arm">' in s) + 1
    _git(repo, "add", "-A", env=env)
    r = _git(repo, "commit", "-m", "break the SRDF", env=env)
    out = r.stdout + r.stderr
    assert r.returncode != 0, out
    assert out.count("Failed") == 2, out
    assert f"panda.srdf:{group_line}: error: [srdf-unknown-link]" in out and "panda_link88" in out
    assert re.search(r"^unsafe +panda_link0 +panda_link6 +Never ", out, re.M), out
    assert _git(repo, "log", "--oneline", env=env).stdout.count("\n") == 2  # the broken commit was refused
