# pre-commit hooks of setup-assist (docs/validate-ci.md#pre-commit). Both map the changed files to
# the MoveIt config packages they are in (the nearest directory with .setup_assistant, or with
# package.xml and config/), so a commit that touches pkg/config/x.srdf validates pkg once.
# Fast defaults; add options with `args:` (e.g. [--package-path, src, --strict]; any other option
# of validate/audit as --arg=--queries=5).
- id: setup-assist-validate
  name: setup-assist validate (MoveIt config packages)
  description: static checks of every MoveIt config package the commit touches (add --dynamic to plan too)
  entry: setup-assist hook --run validate
  language: python
  files: (^|/)(\.setup_assistant|package\.xml|CMakeLists\.txt|config/.+\.(srdf|srdf\.xacro|ya?ml|urdf|xacro|rviz)|launch/.+\.py)$
  require_serial: true
- id: setup-assist-audit
  name: setup-assist audit (disabled collision pairs of the SRDFs)
  description: re-checks the disable_collisions entries of every SRDF the commit touches against the robot's URDF
  entry: setup-assist hook --run audit
  language: python
  files: \.srdf(\.xacro)?$
  require_serial: true
