# A composite GitHub Action: install setup-assist, run validate / audit / batch on the given paths
# with annotations on the changed lines, upload the SARIF to code scanning and the JUnit as an
# artifact, and fail the job on errors. Documented in docs/validate-ci.md#the-github-action.
#
# Every input reaches the run: steps through env: (never pasted into the script), so paths with
# spaces or shell characters are safe; tests/test_action.py runs these steps the same way.
name: setup-assist
description: Validate MoveIt 2 config packages and audit their SRDFs (annotations, SARIF, JUnit)
branding: {icon: check-circle, color: blue}
inputs:
  command:
    description: validate (config packages), audit (SRDFs or config packages) or batch (fleet manifests)
    default: validate
  paths:
    description: >
      Whitespace-separated targets: config package directories (validate, audit), SRDF files (audit),
      fleet manifests (batch)
    required: true
  robot:
    description: "audit only: the URDF/xacro to audit against (default: the one each package names)"
    default: ""
  package-path:
    description: Whitespace-separated --package-path values (where the robot description packages live)
    default: ""
  args:
    description: More options for every run, split at whitespace (e.g. "--no-dynamic --strict --queries 20")
    default: ""
  output-dir:
    description: Where the SARIF, the JUnit files and batch outputs go
    default: setup-assist-results
  install:
    description: >
      What `pip install` installs (a version spec, a wheel path, several pip arguments);
      empty: setup-assist is already on PATH
    default: setup-assist
  python-version:
    description: Python for setup-assist (actions/setup-python); empty to use the runner's python3
    default: "3.11"
  upload-sarif:
    description: Upload the SARIF to GitHub code scanning (needs permissions security-events write)
    default: "true"
  sarif-category:
    description: Code scanning category (one per workflow job that uploads)
    default: setup-assist
  fail-on-findings:
    description: Fail the job when a run exits non-zero (errors; with --strict, warnings too)
    default: "true"
outputs:
  exit-code:
    description: The worst exit code of the runs (0 clean, 1 findings, 2 usage error)
    value: ${{ steps.run.outputs.exit-code }}
  sarif:
    description: The merged SARIF file
    value: ${{ steps.run.outputs.sarif }}
runs:
  using: composite
  steps:
    - if: inputs.python-version != ''
      uses: actions/setup-python@v5
      with:
        python-version: ${{ inputs.python-version }}
    - name: install setup-assist
      if: inputs.install != ''
      shell: bash
      env:
        INPUT_INSTALL: ${{ inputs.install }}
      run: |
        set -euo pipefail
        read -r -a spec <<< "$INPUT_INSTALL"
        python -m pip install --disable-pip-version-check -q "${spec[@]}"
        setup-assist --version
    - name: setup-assist ${{ inputs.command }}
      id: run
      shell: bash
      env:
        INPUT_COMMAND: ${{ inputs.command }}
        INPUT_PATHS: ${{ inputs.paths }}
        INPUT_ROBOT: ${{ inputs.robot }}
        INPUT_PACKAGE_PATH: ${{ inputs.package-path }}
        INPUT_ARGS: ${{ inputs.args }}
        INPUT_OUTPUT_DIR: ${{ inputs.output-dir }}
      run: |
        set +e -uo pipefail  # the runner starts bash with -e: a run's findings must not stop the loop
        out="$INPUT_OUTPUT_DIR"
        mkdir -p "$out"
        read -r -a targets <<< "$INPUT_PATHS"
        read -r -a pp <<< "$INPUT_PACKAGE_PATH"
        read -r -a extra <<< "$INPUT_ARGS"
        common=()
        for p in "${pp[@]}"; do common+=(--package-path "$p"); done
        case "$INPUT_COMMAND" in validate|audit|batch) ;; *) echo "::error title=setup-assist::command must be validate, audit or batch, got '$INPUT_COMMAND'"; exit 2;; esac
        [ "${#targets[@]}" -gt 0 ] || { echo "::error title=setup-assist::no paths given"; exit 2; }
        worst=0; sarifs=(); i=0
        for t in "${targets[@]}"; do
          i=$((i + 1))
          name="$INPUT_COMMAND-$i"
          case "$INPUT_COMMAND" in
            validate) cmd=(setup-assist validate "$t" "${common[@]}" --junit "$out/$name.xml" --json "$out/$name.json") ;;
            audit)
              robot="$INPUT_ROBOT"
              if [ -z "$robot" ]; then  # the URDF the package names (as the pre-commit hook does)
                cmd=(setup-assist hook --run audit --samples 10000 --budget-s 60 "${common[@]}")
                for a in --junit "$out/$name.xml" --json "$out/$name.json" --format github --sarif "$out/$name.sarif" "${extra[@]}"; do
                  cmd+=("--arg=$a")
                done
                srdf="$t"
                if [ -d "$t" ]; then srdf=$(find "$t/config" -maxdepth 1 -name '*.srdf' 2>/dev/null | sort | head -n 1); fi
                if [ -z "$srdf" ]; then
                  echo "::error title=setup-assist::$t: no config/*.srdf to audit (give the SRDF, or the robot input)"
                  worst=2; continue
                fi
                cmd+=("$srdf")
              else
                cmd=(setup-assist audit "$robot" "$t" "${common[@]}" --junit "$out/$name.xml" --json "$out/$name.json")
              fi ;;
            batch) cmd=(setup-assist batch "$t" -o "$out/$name" --json "$out/$name.json") ;;
          esac
          if [ "${cmd[1]}" != hook ]; then cmd+=(--format github --sarif "$out/$name.sarif" "${extra[@]}"); fi
          echo "::group::${cmd[*]}"
          "${cmd[@]}"; rc=$?
          echo "::endgroup::"
          echo "$t: exit $rc"
          [ "$rc" -gt "$worst" ] && worst=$rc
          [ -f "$out/$name.sarif" ] && sarifs+=("$out/$name.sarif")
          [ -f "$out/$name/junit.xml" ] && cp "$out/$name/junit.xml" "$out/$name.xml"
        done
        sarif="$out/setup-assist.sarif"
        if [ "${#sarifs[@]}" -gt 0 ]; then
          # the interpreter setup-assist runs on (pip, pipx or a venv), not whichever python is first on PATH
          py=$(sed -n '1s/^#!//p' "$(command -v setup-assist)")
          $py -m setup_assist.ci_formats merge "$sarif" "${sarifs[@]}" || worst=3
          echo "sarif=$sarif" >> "$GITHUB_OUTPUT"
        fi
        echo "exit-code=$worst" >> "$GITHUB_OUTPUT"
        exit 0
    - name: upload SARIF to code scanning
      if: always() && inputs.upload-sarif == 'true' && steps.run.outputs.sarif != ''
      uses: github/codeql-action/upload-sarif@v3
      with:
        sarif_file: ${{ steps.run.outputs.sarif }}
        category: ${{ inputs.sarif-category }}
    - name: upload the JUnit and SARIF files
      if: always()
      uses: actions/upload-artifact@v4
      with:
        name: setup-assist-${{ inputs.sarif-category }}
        path: ${{ inputs.output-dir }}
        if-no-files-found: ignore
    - name: fail on findings
      if: always() && inputs.fail-on-findings == 'true'
      shell: bash
      env:
        EXIT_CODE: ${{ steps.run.outputs.exit-code }}
      run: |
        if [ "${EXIT_CODE:-3}" != 0 ]; then
          echo "::error title=setup-assist::setup-assist exited $EXIT_CODE (see the annotations and the job summary)"
          exit 1
        fi
