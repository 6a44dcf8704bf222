"""The installed distribution: its version is Cargo.toml's (single-sourced through maturin),
its metadata carries the licence expression and both licence texts, and the extension
module is the stable-ABI (abi3) build that one wheel serves every CPython >= 3.9 with."""

import importlib.machinery
import importlib.metadata
import pathlib
import re
import sysconfig

import pytest

import lambdacirc as lc
from lambdacirc import _core

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _cargo_version():
    """The `version` of Cargo.toml's [package] table (a regex: tomllib is 3.11+)."""
    text = (ROOT / "Cargo.toml").read_text(encoding="utf-8")
    package = re.search(r"^\[package\]\n(.*?)(?=^\[)", text, re.M | re.S).group(1)
    return re.search(r'^version\s*=\s*"([^"]+)"', package, re.M).group(1)


def test_version_is_cargo_version():
    assert lc.__version__ == _cargo_version()
    assert importlib.metadata.version("lambdacirc") == _cargo_version()


def test_metadata_licence():
    dist = importlib.metadata.distribution("lambdacirc")
    assert dist.metadata["License-Expression"] == "MIT OR Apache-2.0"
    files = {pathlib.PurePath(str(f)).name for f in dist.files or ()}
    assert {"LICENSE-MIT", "LICENSE-APACHE"} <= files


@pytest.mark.skipif(
    bool(sysconfig.get_config_var("Py_GIL_DISABLED")),
    reason="free-threaded CPython has no stable ABI: pyo3 builds a version-specific module",
)
def test_extension_is_abi3():
    # `.abi3.so` on Linux and macOS, `.pyd` without a version tag on Windows.
    name = pathlib.Path(_core.__file__).name
    suffixes = importlib.machinery.EXTENSION_SUFFIXES
    version_specific = [s for s in suffixes if "abi3" not in s and s != ".pyd" and s != ".so"]
    assert ".abi3." in name or name.endswith(".pyd"), name
    assert not any(name.endswith(s) for s in version_specific), name
