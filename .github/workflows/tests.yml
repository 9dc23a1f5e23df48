# The tox matrix of scripts/test.sh (.ci/run), one GitHub job per tox environment, plus
# the environments that only run here: the Python 3.12 factor and the actionlint check.
# tests/test_workflow.py validates this file offline (GitHub-workflow JSON schema,
# actionlint) and checks that its environments are exactly those of `tox list`.
name: tests

on:
  push:
  pull_request:
  workflow_dispatch:

permissions:
  contents: read

concurrency:
  group: tests-${{ github.ref }}
  cancel-in-progress: true

env:
  # constraints.txt pins torch==2.13.0; from PyPI alone that is the multi-GB CUDA build.
  # The CPU wheel index offers 2.13.0+cpu, which satisfies the pin and sorts above it.
  PIP_EXTRA_INDEX_URL: https://download.pytorch.org/whl/cpu
  PIP_DISABLE_PIP_VERSION_CHECK: "1"
  # tox-uv installs the environments with uv, which reads its own settings: the same CPU index,
  # and pip's rule of taking the best version from any index (uv's default takes the first index).
  UV_EXTRA_INDEX_URL: https://download.pytorch.org/whl/cpu
  UV_INDEX_STRATEGY: unsafe-best-match
  # HFPC_REQUIRE_BACKENDS / HFPC_BACKENDS are set per environment in tox.ini (a missing
  # simulator fails mujoco, pybullet, dart, property and paper); nothing here overrides them.

jobs:
  tox:
    name: ${{ matrix.env }} (Python ${{ matrix.python }})
    runs-on: ubuntu-latest
    timeout-minutes: 60
    strategy:
      fail-fast: false
      matrix:
        python: ["3.11"]
        env: [core, mujoco, pybullet, dart, property, paper, lint, fuzz-short, workflow]
        include:
          # pybullet 3.2.7 has no cp312 wheel (README, "Python 3.12"): no py312-pybullet
          - {python: "3.12", env: py312-core}
          - {python: "3.12", env: py312-mujoco}
          - {python: "3.12", env: py312-dart}
          - {python: "3.12", env: py312-property}
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: ${{ matrix.python }}
          cache: pip
          cache-dependency-path: |
            constraints.txt
            pyproject.toml
      - name: Install tox and tox-uv (pinned)
        run: python -m pip install -c constraints.txt tox tox-uv
      - name: tox -e ${{ matrix.env }}
        env:
          HFPC_PAPER_OUT: ${{ github.workspace }}/paper-results
          TOX_ENV: ${{ matrix.env }}
        run: python -m tox -e "$TOX_ENV"
      - name: Upload the reproduction results
        if: ${{ always() && matrix.env == 'paper' }}
        uses: actions/upload-artifact@v4
        with:
          name: paper-results
          path: paper-results/
          if-no-files-found: error
