"""docs/components/ is generated from the descriptors (edl-inspect): a page
that no longer matches its plugin fails here."""
import subprocess
import sys

from conftest import BUILD, ROOT


def test_component_pages_match_descriptors():
    p = subprocess.run([sys.executable, str(ROOT / "tools/component_docs.py"), "--check", "--build", str(BUILD)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
