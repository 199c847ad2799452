"""The code base stays clean under the project's ruff configuration."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_ruff_check_passes():  # ruff comes with the test extra
    out = subprocess.run([sys.executable, "-m", "ruff", "check", "hcnm_lab", "tests",
                          "plugins"], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def test_readme_test_command_is_what_ci_runs():
    """README's test command is .ci/run's venv, install and pytest lines, as typed by hand."""
    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    venv = next(line for line in ci if line.startswith("python3 -m venv"))
    install = next(line for line in ci if line.startswith("python -m pip install --quiet -e"))
    pytest = next(line for line in ci if line.startswith("python -m pytest"))
    command = " && ".join([venv, ". .venv/bin/activate", install.replace("--quiet ", ""), pytest])
    assert f"```bash\n{command}\n```" in (ROOT / "README.md").read_text()


def test_readme_links_resolve():
    """Every relative link of README.md and docs/*.md names a file that exists."""
    import re

    for page in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for target in re.findall(r"\]\(([^)#:]+)(?:#[^)]*)?\)", page.read_text()):
            assert (page.parent / target).exists(), f"{page.name}: {target}"
