"""`cmake --install` puts a package that imports with this interpreter (into a temporary
prefix; the directory under it is the configured SHCT_PYTHON_INSTALL_DIR)."""

import glob
import os
import subprocess
import sys

import pytest

BUILD = os.environ.get("SHCT_BUILD_DIR")


@pytest.mark.skipif(not BUILD, reason="SHCT_BUILD_DIR not set (ctest sets it)")
def test_installed_package_imports(tmp_path):
    subprocess.run(["cmake", "--install", BUILD, "--prefix", str(tmp_path)], check=True,
                   capture_output=True)
    inits = glob.glob(str(tmp_path / "lib" / "python3*" / "*-packages" / "shct" /
                          "__init__.py"))
    assert len(inits) == 1, inits
    site = os.path.dirname(os.path.dirname(inits[0]))
    out = subprocess.run([sys.executable, "-c", "import shct; print(shct.__file__, "
                          "shct.__python__)"], env={**os.environ, "PYTHONPATH": site},
                         cwd=str(tmp_path), capture_output=True, text=True,
                         check=True).stdout.split()
    assert out[0].startswith(site) and os.path.samefile(out[1], sys.executable)
