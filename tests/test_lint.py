"""The code base stays clean under the project's ruff configuration."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_ruff_check_passes():  # ruff comes with the test extra
    out = subprocess.run([sys.executable, "-m", "ruff", "check", "hcnm_lab", "tests",
                          "plugins"], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def test_readme_test_command_is_what_ci_runs():
    """README's test command is .ci/run's venv, install and pytest lines, as typed by hand."""
    import re

    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    venv = next(line for line in ci if line.startswith("python3 -m venv"))
    install = next(line for line in ci if line.startswith("python -m pip install --quiet -c "
                                                          "constraints.txt -e"))
    pytest = next(line for line in ci if line.startswith("python -m pytest"))
    command = " && ".join([venv, ". .venv/bin/activate", install.replace("--quiet ", ""), pytest])
    readme = (ROOT / "README.md").read_text()
    assert f"```bash\n{command}\n```" in readme
    # a system package CI installs besides (the UI test's browser) the README names too
    for line in ci:
        if "apt-get install" in line:
            words = re.split(r"[);>|&]", line.split("apt-get install", 1)[1])[0].split()
            for package in [w for w in words if w[0].isalpha()]:  # not -y, >/dev/null
                assert f"`apt-get install {package}`" in readme, package


@pytest.mark.slow
def test_readme_shows_what_the_main_job_prints(tmp_path):
    """The lines README.md quotes from the main job are the lines it prints on stdout (its
    console table, summary and the line saying where the run is stored; ``<run id>`` and
    ``<here>`` stand for the run's id and the directory it ran in)."""
    import re

    readme = (ROOT / "README.md").read_text()
    quoted = re.search(r"```text\n(round  kind.*?)```", readme, re.S).group(1).splitlines()
    out = subprocess.run([sys.executable, "-m", "hcnm_lab", "env=mixed", "learner=hcnm",
                          "tracking.figures=false"], cwd=tmp_path, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    printed = out.stdout.splitlines()
    lines = [line for line in quoted if line.strip() != "..."]
    assert len(lines) >= 6 and lines[-2].startswith("summary:"), lines
    for line in lines[:-1]:
        assert line in printed, line
    stored = re.escape(lines[-1]).replace(re.escape("<run id>"), "[0-9a-f]{32}").replace(
        re.escape("<here>"), re.escape(str(tmp_path.resolve())))
    assert re.fullmatch(stored, printed[-1]), (lines[-1], printed[-1])


def test_readme_links_resolve():
    """Every relative link of README.md and docs/*.md names a file that exists."""
    import re

    for page in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for target in re.findall(r"\]\(([^)#:]+)(?:#[^)]*)?\)", page.read_text()):
            assert (page.parent / target).exists(), f"{page.name}: {target}"


def test_the_scene_files_of_readme_and_docs_are_valid_scenes(tmp_path):
    """The YAML scene examples of README.md and docs/scenarios.md pass the scene checks
    and build a world (run by path, as they tell a user to)."""
    import re

    from hcnm_lab.config.assemble import assemble

    found = 0
    for page in (ROOT / "README.md", ROOT / "docs" / "scenarios.md"):
        for i, text in enumerate(re.findall(r"```yaml\n(.*?)```", page.read_text(), re.S)):
            if "arena:" not in text:
                continue
            name = re.search(r"^name: (\w+)", text, re.M)  # a scene is named by its file
            f = tmp_path / f"{page.stem}_{i}" / f"{name.group(1) if name else 'scene'}.yaml"
            f.parent.mkdir()
            f.write_text(text)
            _, world = assemble([f"env={f}", "max_rounds=1"], path_ratio=False)
            assert world.engine.scene.obstacles, f"{page.name}: example {i}"
            found += 1
    assert found >= 2


def _tracked_text_files() -> list[Path]:
    out = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout.split()
    keep = (".py", ".md", ".yaml", ".yml", ".toml", ".ipynb", ".txt", "run")
    return [ROOT / f for f in out if f.endswith(keep) and (ROOT / f).is_file()]


def test_the_project_stands_alone():
    """Nothing points outside the repository (a clone has no sibling folder of shared
    files), and every ``docs/model.md §N`` a file cites is a section of docs/model.md."""
    import re

    model = (ROOT / "docs" / "model.md").read_text()
    sections = set(re.findall(r"^## (\d+)\. ", model, re.M))
    assert sections == {str(n) for n in range(1, 9)}, sections
    cited = 0
    for f in _tracked_text_files():
        text = f.read_text(errors="replace")
        rel = f.relative_to(ROOT)
        assert "../" + "shared" not in text, f"{rel} points outside the repository"
        assert not re.search(r"\bS" + r"PEC\b", text), f"{rel} cites a spec a clone lacks"
        for first, last in re.findall(r"docs/model\.md §(\d+)(?:-(\d+))?", text):
            for n in {first, last or first}:
                assert n in sections, f"{rel} cites docs/model.md §{n}, which is not there"
                cited += 1
    assert cited > 20  # the docstrings do cite it
