"""The committed tables and README blocks are what the code writes from the committed run folders.

No simulation and no training: ``python -m drif.report`` (README's tables block and
``results/tables/``, and the five archived or recipe folders' own tables) and every ``results/*/*.py`` that
writes README blocks (``SCRIPTS``) are run again, each writing into copies, and the
copies must equal the committed files (a script that skips a block for want of its runs leaves
that block unchecked). A change to the report code, a compare script or a run
folder that would change a committed number fails here until its command is rerun and the output
committed; the failure names the file, the command and the first line that differs.
"""
import difflib
import glob
import json
import os
import shutil
import subprocess
import sys

import pytest

from drif.report import report

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "results")
#: the results folders whose own tables ``python -m drif.report --results results/<f> --readme ''`` writes
RECIPE_FOLDERS = ("blind_recipe", "paper_recipe", "sweep_from_nothing", "sweep_narrow_heads", "wide_heads_recipe")
#: every results script that writes README blocks (each through drif.report.write_blocks, ema's
#: through lr_schedule's main), with its invocations; results/recovery/compare.py only prints
SCRIPTS = [(s, []) for s in ("ablation_seeds/compare.py", "comfort/compare.py", "contacts/compare.py", "cpu_type/compare.py", "ema/compare.py",
                             "ema_rows/compare.py", "hit_vehicles/compare.py", "lr_schedule/compare.py",
                             "more_routes/compare.py", "more_routes/spread.py", "more_seeds/compare.py",
                             "onramp_lead/compare.py", "openblas/compare.py", "path_recipe/compare.py", "risk_seeds/compare.py",
                             "path_recipe/status.py", "source_seeds/compare.py", "stage2_epochs/compare.py", "sweep_from_nothing/status.py",
                             "sweep_narrow_heads/by_scenario.py")]
SCRIPTS.append(("sweep_from_nothing/status.py", ["--folder", "results/sweep_narrow_heads"]))
SCRIPTS.append(("sweep_from_nothing/status.py", ["--folder", "results/sweep_pinned", "--runs", "results",
                                                 "--committed", "results/sweep_narrow_heads"]))
SCRIPTS.append(("sweep_from_nothing/status.py", ["--folder", "results/sweep_pinned_clean", "--committed", "results"]))
#: runs a results script with drif.report.write_block redirected to copies of the READMEs it
#: writes (``<n>.md`` in the copies folder, and ``copies.json``: each copy -> its README's path)
RUNNER = """
import json, os, runpy, shutil, sys
script, copies, *args = sys.argv[1:]
import drif.report as r
real, made = r.write_block, {}
def to_copy(readme, name, body):
    readme = os.path.abspath(readme)
    if readme not in made:
        made[readme] = os.path.join(copies, f"{len(made)}.md")
        shutil.copyfile(readme, made[readme])
        with open(os.path.join(copies, "copies.json"), "w") as f:
            json.dump({v: k for k, v in made.items()}, f)
    return real(made[readme], name, body)
r.write_block = to_copy
sys.argv = [script, *args]
sys.path.insert(0, os.path.dirname(script))     # as `python <script>` puts it
runpy.run_path(script, run_name="__main__")
"""


def _same(committed: str, written: str, command: str):
    with open(committed) as f:
        a = f.read()
    with open(written) as f:
        b = f.read()
    if a != b:
        diff = [line for line in difflib.unified_diff(a.splitlines(), b.splitlines(), lineterm="", n=0)
                if line[:1] in "+-" and not line.startswith(("---", "+++"))]
        first = [next((repr(line[1:][:160]) for line in diff if line[0] == sign), "no line") for sign in "-+"]
        pytest.fail(f"{os.path.relpath(committed, ROOT)} is not what `{command}` writes (committed {first[0]}, "
                    f"written {first[1]}); rerun it and commit the result")


def test_every_block_writing_script_is_checked():
    """Every results script that calls write_blocks is in SCRIPTS, and every one listed exists."""
    listed = {s for s, _ in SCRIPTS}
    for path in glob.glob(os.path.join(RESULTS, "*", "*.py")):
        with open(path) as f:
            if "write_blocks(" in f.read():
                assert os.path.relpath(path, RESULTS) in listed, f"{path} writes README blocks: add it to SCRIPTS"
    assert all(os.path.exists(os.path.join(RESULTS, s)) for s in listed)


@pytest.mark.parametrize("script,args", SCRIPTS, ids=[" ".join([s, *a]) for s, a in SCRIPTS])
def test_results_script_rewrites_its_committed_blocks_unchanged(script, args, tmp_path):
    command = " ".join(["python", f"results/{script}", *args])
    p = subprocess.run([sys.executable, "-c", RUNNER, os.path.join(RESULTS, script), str(tmp_path), *args],
                       cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 0, f"`{command}` failed: {p.stderr.strip().splitlines()[-1:]}"
    assert (tmp_path / "copies.json").exists(), f"`{command}` wrote no README block"
    with open(tmp_path / "copies.json") as f:
        copies = json.load(f)
    for copy, readme in copies.items():
        _same(readme, copy, command)


@pytest.mark.parametrize("folder", ["", *RECIPE_FOLDERS])
def test_report_rewrites_the_committed_tables_unchanged(folder, tmp_path):
    """``python -m drif.report`` over ``results/`` (and README's tables block), and over each
    recipe folder with ``--readme ''``: every committed Markdown, CSV and LaTeX table is rewritten
    byte for byte. (The charts are not compared: PNG bytes depend on matplotlib's build.)"""
    src = os.path.join(RESULTS, folder) if folder else RESULTS
    os.symlink(os.path.join(src, "runs"), tmp_path / "runs")
    readme = None
    if not folder:
        readme = str(tmp_path / "README.md")
        shutil.copyfile(os.path.join(ROOT, "README.md"), readme)
    cwd = os.getcwd()
    os.chdir(ROOT)                  # the report reads ablations/ relative to the repository
    try:
        report(str(tmp_path), os.path.join(ROOT, "ablations"), readme)
    finally:
        os.chdir(cwd)
    command = "python -m drif.report" + (f" --results results/{folder} --readme ''" if folder else "")
    committed = sorted(glob.glob(os.path.join(src, "tables", "*.*")))
    tables = [p for p in committed if p.rsplit(".", 1)[1] in ("md", "csv", "tex")]
    assert tables, f"no committed tables under {os.path.relpath(src, ROOT)}/tables"
    assert sorted(os.listdir(tmp_path / "tables")) == sorted(os.path.basename(p) for p in tables), \
        f"`{command}` writes other tables than results/{folder + '/' if folder else ''}tables/ holds"
    for p in tables:
        _same(p, str(tmp_path / "tables" / os.path.basename(p)), command)
    if readme:
        _same(os.path.join(ROOT, "README.md"), readme, command)
