"""action.yml (the composite GitHub Action): its run: steps executed in bash the way the runner
does, with each step's env: after ``${{ inputs.x }}`` / ``${{ steps.id.outputs.y }}`` substitution
and its ``if:`` evaluated; ``uses:`` steps (setup-python, upload-sarif, upload-artifact) are only
checked for their inputs. The install step pip-installs the wheel built from this checkout."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
ACTION = yaml.safe_load((REPO / "action.yml").read_text(encoding="utf-8"))
_EXPR = re.compile(r"\$\{\{\s*(.+?)\s*\}\}")

pytestmark = pytest.mark.erd


def _value(expr: str, inputs: dict, steps: dict) -> str:
    kind, _, rest = expr.partition(".")
    if kind == "inputs":
        return inputs[rest]
    if kind == "steps":
        sid, _, out = rest.partition(".outputs.")
        return steps.get(sid, {}).get(out, "")
    raise AssertionError(f"expression the test does not know: {expr}")


def _subst(text: str, inputs: dict, steps: dict) -> str:
    return _EXPR.sub(lambda m: _value(m.group(1), inputs, steps), str(text))


def _condition(cond: str | None, inputs: dict, steps: dict, failed: bool) -> bool:
    """The subset of the expression syntax action.yml uses: always(), ==, !=, &&, ||, '' strings."""
    if cond is None:
        return not failed
    cond = _EXPR.sub(lambda m: m.group(1), cond)
    py = re.sub(r"\b(inputs|steps)\.[A-Za-z0-9_.-]+", lambda m: repr(_value(m.group(0), inputs, steps)), cond)
    py = py.replace("always()", "True").replace("&&", " and ").replace("||", " or ")
    return bool(eval(py, {"__builtins__": {}}))  # noqa: S307 - our own action.yml


def run_action(inputs: dict, *, cwd: Path, path: str) -> dict:
    """Run the composite's steps; ``{"steps": {id: outputs}, "log": text, "failed": step name or None,
    "uses": [(action, with)], "summary": step summary text}``."""
    values = {k: str(v.get("default", "")) for k, v in ACTION["inputs"].items()}
    unknown = set(inputs) - set(values)
    assert not unknown, f"no such inputs: {unknown}"
    values.update(inputs)
    assert all(v.get("required") is not True or k in inputs for k, v in ACTION["inputs"].items())
    steps: dict[str, dict] = {}
    log, uses, failed = [], [], None
    summary = cwd / "step_summary.md"
    for i, step in enumerate(ACTION["runs"]["steps"]):
        if not _condition(step.get("if"), values, steps, failed is not None):
            continue
        if "uses" in step:
            uses.append((step["uses"], {k: _subst(v, values, steps) for k, v in step.get("with", {}).items()}))
            continue
        assert step["shell"] == "bash"
        assert "${{" not in step["run"], "inputs must reach run: scripts through env:, not pasted in"
        out_file = cwd / f"github_output_{i}"
        out_file.write_text("")
        env = {
            **os.environ,
            "PATH": path,
            "GITHUB_OUTPUT": str(out_file),
            "GITHUB_STEP_SUMMARY": str(summary),
            "GITHUB_WORKSPACE": str(cwd),
            "GITHUB_ACTION_PATH": str(REPO),
            **{k: _subst(v, values, steps) for k, v in step.get("env", {}).items()},
        }
        script = cwd / f"step_{i}.sh"
        script.write_text(step["run"])
        # the runner's command line for shell: bash
        p = subprocess.run(
            ["bash", "--noprofile", "--norc", "-eo", "pipefail", str(script)],
            cwd=cwd,
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )
        name = _subst(step.get("name", ""), values, steps)
        log.append(f"--- {name}: exit {p.returncode}\n{p.stdout}{p.stderr}")
        if "id" in step:
            steps[step["id"]] = dict(line.split("=", 1) for line in out_file.read_text().splitlines() if "=" in line)
        if p.returncode != 0 and failed is None:
            failed = name
    return {
        "steps": steps,
        "log": "\n".join(log),
        "failed": failed,
        "uses": uses,
        "summary": summary.read_text() if summary.exists() else "",
    }


@pytest.fixture(scope="module")
def workspace(tmp_path_factory, erd):
    """A description repository: a clean generated panda package and a copy with a broken SRDF."""
    from setup_assist.cli import main

    r = erd("panda")
    ws = tmp_path_factory.mktemp("workspace")
    clean = ws / "src" / "panda_moveit_config"
    assert (
        main(
            [
                "generate",
                str(r.urdf),
                "-o",
                str(clean),
                "--package-path",
                str(r.share),
                "--samples",
                "2000",
                "--jobs",
                "1",
                "-q",
            ]
        )
        == 0
    )
    broken = ws / "src" / "broken_moveit_config"
    shutil.copytree(clean, broken)
    srdf = broken / "config" / "panda.srdf"
    text = srdf.read_text().replace('tip_link="panda_link8"', 'tip_link="panda_link88"')
    srdf.write_text(text)
    line = next(i for i, s in enumerate(text.splitlines()) if '<group name="arm">' in s) + 1
    return ws, r, line


def test_validate_through_the_action(workspace, fresh_venv, wheel, check_sarif):
    ws, r, line = workspace
    path = f"{fresh_venv / 'bin'}{os.pathsep}{os.environ['PATH']}"
    common = {
        "package-path": str(r.share),
        "args": "--no-dynamic",
        "install": f"--no-deps --no-index --ignore-installed {wheel}",
    }
    res = run_action({**common, "paths": "src/panda_moveit_config"}, cwd=ws, path=path)
    assert res["failed"] is None, res["log"]
    assert res["steps"]["run"]["exit-code"] == "0", res["log"]
    assert "setup-assist 0." in res["log"]  # the install step ran the installed CLI
    assert [u for u, _ in res["uses"]] == [
        "actions/setup-python@v5",
        "github/codeql-action/upload-sarif@v3",
        "actions/upload-artifact@v4",
    ]
    sarif_path = res["steps"]["run"]["sarif"]
    assert res["uses"][1][1] == {"sarif_file": sarif_path, "category": "setup-assist"}
    check_sarif(json.loads((ws / sarif_path).read_text()))
    assert (ws / "setup-assist-results" / "validate-1.xml").is_file()

    # both packages, one broken: annotated on the SRDF line, one merged SARIF, the job fails
    res = run_action(
        {**common, "paths": "src/panda_moveit_config src/broken_moveit_config", "output-dir": "out2"}, cwd=ws, path=path
    )
    assert res["failed"] == "fail on findings", res["log"]
    assert res["steps"]["run"]["exit-code"] == "1"
    assert f"::error file=src/broken_moveit_config/config/panda.srdf,line={line}," in res["log"]
    log = json.loads((ws / "out2" / "setup-assist.sarif").read_text())
    check_sarif(log)
    (run,) = log["runs"]
    errors = [x for x in run["results"] if x["level"] == "error"]
    assert [e["locations"][0]["physicalLocation"] for e in errors] == [
        {
            "artifactLocation": {"uri": "src/broken_moveit_config/config/panda.srdf", "uriBaseId": "%SRCROOT%"},
            "region": {"startLine": line},
        }
    ]
    assert all(run["tool"]["driver"]["rules"][x["ruleIndex"]]["id"] == x["ruleId"] for x in run["results"])
    assert {f"validate-{i}.xml" for i in (1, 2)} <= {p.name for p in (ws / "out2").iterdir()}
    assert "### setup-assist validate src/broken_moveit_config: FAILED" in res["summary"]


def test_audit_through_the_action_finds_the_package_urdf(workspace, check_sarif):
    ws, r, _ = workspace
    pkg = ws / "src" / "planted_moveit_config"
    shutil.copytree(ws / "src" / "panda_moveit_config", pkg)
    shutil.copy(REPO / "tests" / "audit" / "data" / "panda_planted.srdf", pkg / "config" / "panda.srdf")
    venv_bin = Path(sys.executable).parent
    res = run_action(
        {
            "command": "audit",
            "paths": "src/planted_moveit_config",
            "package-path": str(r.share),
            "args": "--samples 0 --jobs 1",
            "install": "",
            "python-version": "",
            "upload-sarif": "false",
            "output-dir": "audit-out",
        },
        cwd=ws,
        path=f"{venv_bin}{os.pathsep}{os.environ['PATH']}",
    )
    assert res["failed"] == "fail on findings" and res["steps"]["run"]["exit-code"] == "1", res["log"]
    assert [u for u, _ in res["uses"]] == ["actions/upload-artifact@v4"]
    assert res["log"].count("::error file=src/planted_moveit_config/config/panda.srdf,line=") == 2, res["log"]
    log = json.loads((ws / "audit-out" / "setup-assist.sarif").read_text())
    check_sarif(log)
    assert sum(x["ruleId"] == "audit-unsafe" for x in log["runs"][0]["results"]) == 2
    assert (ws / "audit-out" / "audit-1.xml").is_file() and (ws / "audit-out" / "audit-1.json").is_file()


def test_bad_command_is_a_usage_error(tmp_path):
    res = run_action(
        {"command": "lint", "paths": "x", "install": "", "python-version": ""}, cwd=tmp_path, path=os.environ["PATH"]
    )
    assert res["failed"] == "setup-assist lint" and "command must be validate, audit or batch" in res["log"]
