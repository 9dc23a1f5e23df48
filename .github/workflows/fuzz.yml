# The long fuzz profile (>= 10,000 examples per property), weekly, one job per property
# module.  It runs in hypothesis' database mode (scripts/fuzz.py --database): hypothesis
# ignores its example database in a seeded run, so here each test draws its own seed and
# every counterexample is saved in .hypothesis/examples.  Each job uploads that database,
# its output and any counterexample (printed with its @reproduce_failure blob); copying the
# artifact's .hypothesis/ into a checkout and running `tox -e fuzz -- property_tests/<module>.py`
# replays the counterexample first.  (The per-push fuzz-short job is seeded and prints its
# seed instead.)  The module list is read from property_tests/, so a new property module is
# fuzzed without editing this file.
name: fuzz

on:
  schedule:
    - cron: "17 3 * * 1"  # Mondays, 03:17 UTC
  workflow_dispatch:

permissions:
  contents: read

env:
  # see tests.yml: the CPU build of the pinned torch==2.13.0
  PIP_EXTRA_INDEX_URL: https://download.pytorch.org/whl/cpu
  PIP_DISABLE_PIP_VERSION_CHECK: "1"
  # tox-uv installs the environments with uv, which reads its own settings: the same CPU index,
  # and pip's rule of taking the best version from any index (uv's default takes the first index).
  UV_EXTRA_INDEX_URL: https://download.pytorch.org/whl/cpu
  UV_INDEX_STRATEGY: unsafe-best-match

jobs:
  modules:
    runs-on: ubuntu-latest
    outputs:
      modules: ${{ steps.list.outputs.modules }}
    steps:
      - uses: actions/checkout@v4
      - id: list
        name: List the property modules
        run: |
          modules=$(python3 -c 'import json, pathlib; print(json.dumps(sorted(p.stem for p in pathlib.Path("property_tests").glob("test_p*.py"))))')
          echo "modules=$modules" >> "$GITHUB_OUTPUT"
          echo "property modules: $modules"

  fuzz:
    needs: modules
    name: fuzz ${{ matrix.module }}
    runs-on: ubuntu-latest
    timeout-minutes: 180
    strategy:
      fail-fast: false
      matrix:
        module: ${{ fromJSON(needs.modules.outputs.modules) }}
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
          cache: pip
          cache-dependency-path: |
            constraints.txt
            pyproject.toml
      - name: Install tox and tox-uv (pinned)
        run: python -m pip install -c constraints.txt tox tox-uv
      - name: tox -e fuzz
        shell: bash
        env:
          MODULE: ${{ matrix.module }}
        run: python -m tox -e fuzz -- "property_tests/$MODULE.py" 2>&1 | tee fuzz-output.txt
      - name: Extract any counterexample
        if: ${{ always() }}
        run: grep -n -A 40 -E "Falsifying example|reproduce_failure" fuzz-output.txt > counterexample.txt || echo "no counterexample" > counterexample.txt
      - name: Upload the hypothesis database, the output and any counterexample
        if: ${{ always() }}
        uses: actions/upload-artifact@v4
        with:
          name: fuzz-${{ matrix.module }}-run-${{ github.run_id }}
          path: |
            .hypothesis/
            fuzz-output.txt
            counterexample.txt
          include-hidden-files: true
          if-no-files-found: warn
