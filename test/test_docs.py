"""The documents that quote results agree with results/, and the results tree is described."""

import importlib.util
import re

from conftest import REPO


def _results_doc():
    spec = importlib.util.spec_from_file_location("results_doc", REPO / "scripts" / "results_doc.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_results_md_is_what_the_script_writes_from_results():
    mod = _results_doc()
    assert (REPO / "docs" / "RESULTS.md").read_text() == "\n".join(mod.results_doc()) + "\n"


def test_readme_results_block_is_what_the_script_writes_from_results():
    mod = _results_doc()
    text = (REPO / "README.md").read_text()
    assert text.count(mod.BEGIN) == 1 and text.count(mod.END) == 1
    assert mod.render_readme(text) == text


def test_the_block_follows_the_feasibility_json(tmp_path, monkeypatch):
    """A changed sweep changes the block: the test above cannot pass on a frozen copy."""
    import json
    import shutil

    mod = _results_doc()
    for g in mod.GAITS:
        shutil.copy(REPO / "results" / f"feasibility_{g}.json", tmp_path / f"feasibility_{g}.json")
    d = json.loads((tmp_path / "feasibility_walk.json").read_text())
    d["results"]["0.8"]["cot"] = [9.87] * len(d["results"]["0.8"]["cot"])
    d["summary"]["0.8"]["feasible_range_all"] = [0.1, 0.3]
    (tmp_path / "feasibility_walk.json").write_text(json.dumps(d))
    monkeypatch.setattr(mod, "RESULTS", tmp_path)
    block = "\n".join(mod.readme_block())
    assert "9.87" in block and "0.1-0.3" in block


def test_readme_is_a_short_guide_and_links_resolve():
    text = (REPO / "README.md").read_text()
    assert len(text.splitlines()) <= 300
    for target in re.findall(r"\]\(([^)#\s]+)\)", text):
        if "://" not in target:
            assert (REPO / target).exists(), target


def test_every_results_file_is_named_in_results_readme():
    """results/README.md names each file, or a pattern (glob) that covers it."""
    import fnmatch
    import subprocess

    listed = subprocess.run(["git", "ls-files", "results"], cwd=REPO, capture_output=True, text=True).stdout.split()
    readme = (REPO / "results" / "README.md").read_text()
    patterns = re.findall(r"`(results/[^`\s]+)`", readme)
    missing = [f for f in listed if f != "results/README.md" and not any(fnmatch.fnmatch(f, p) for p in patterns)]
    assert not missing, missing


def test_the_block_shows_tables_6_and_7_once_a_full_evaluation_is_committed(tmp_path, monkeypatch):
    mod = _results_doc()
    monkeypatch.setattr(mod, "RESULTS", tmp_path)
    (tmp_path / "eval").mkdir()
    (tmp_path / "eval" / "table6.md").write_text("Table 6\n\n| | FSM |\n|---|---|\n| CoT | 0.7 (0.4531) |\n")
    (tmp_path / "eval" / "table7.md").write_text("Table 7\n\n| v* | EG |\n")
    block = "\n".join(mod.readme_block())
    assert "| CoT | 0.7 (0.4531) |" in block and "| v* | EG |" in block
    (tmp_path / "eval" / "table6.md").write_text("QUICK MODE\n")  # a smoke run is never shown
    assert mod.eval_tables() is None
