"""Loading libOpenNI2 through the ``openni`` bindings from Debian's multiarch directory.

The bindings look for a file named exactly ``libOpenNI2.so`` in a fixed list of directories that
does not include Debian's ``/usr/lib/<multiarch>`` (reference §13.2); only ``libopenni2-dev``
ships that unversioned name (§13.1). We compute the multiarch directory rather than assuming
x86_64.
"""

from __future__ import annotations

import atexit
import logging
import os
import shutil
import subprocess
import sysconfig
import threading
from pathlib import Path
from types import ModuleType

logger = logging.getLogger(__name__)

LIBRARY_NAME = "libOpenNI2.so"
DEBIAN_PACKAGE = "libopenni2-dev"
ENV_DIRECTORY = "OPENNI2_REDIST64"

_lock = threading.Lock()


class OpenNI2Unavailable(RuntimeError):
    """libOpenNI2 or its Python bindings cannot be loaded; the message says what to install."""


def multiarch_triplet() -> str | None:
    """The Debian multiarch triplet of this Python ("x86_64-linux-gnu", "aarch64-linux-gnu"...)."""
    triplet = sysconfig.get_config_var("MULTIARCH")
    if triplet:
        return str(triplet)
    if shutil.which("dpkg-architecture"):
        result = subprocess.run(
            ["dpkg-architecture", "-qDEB_HOST_MULTIARCH"],
            capture_output=True,
            text=True,
            check=False,
        )
        if result.returncode == 0 and result.stdout.strip():
            return result.stdout.strip()
    return None


def library_directories() -> list[Path]:
    """Where to look for ``libOpenNI2.so``, best first: $OPENNI2_REDIST64, the multiarch dir."""
    directories = []
    if os.environ.get(ENV_DIRECTORY):
        directories.append(Path(os.environ[ENV_DIRECTORY]))
    triplet = multiarch_triplet()
    if triplet:
        directories.append(Path("/usr/lib") / triplet)
    directories += [Path("/usr/lib"), Path("/usr/local/lib")]
    return directories


def find_library(directories: list[Path] | None = None) -> Path:
    """The directory holding ``libOpenNI2.so``.

    Args:
        directories: where to look (default :func:`library_directories`).

    Raises:
        OpenNI2Unavailable: naming the directories searched and the package to install.
    """
    searched = library_directories() if directories is None else directories
    for directory in searched:
        if (directory / LIBRARY_NAME).is_file():
            return directory
    raise OpenNI2Unavailable(
        f"{LIBRARY_NAME} not found in {', '.join(str(d) for d in searched)}; install the Debian "
        f"package {DEBIAN_PACKAGE} (apt-get install {DEBIAN_PACKAGE}), or set ${ENV_DIRECTORY} "
        "to a directory holding it"
    )


def load_openni2() -> ModuleType:
    """Initialise OpenNI2 once per process and return the ``openni.openni2`` module.

    Raises:
        OpenNI2Unavailable: the bindings are not installed or the library cannot be loaded.
    """
    with _lock:
        try:
            from openni import openni2
        except ImportError as error:
            raise OpenNI2Unavailable(
                f"the Python bindings are missing ({error}); pip install openni==2.3.0"
            ) from error
        if openni2.is_initialized():
            return openni2
        directory = find_library()
        try:
            openni2.initialize(str(directory))
        except Exception as error:  # the bindings raise their own InitializationError type
            raise OpenNI2Unavailable(
                f"{directory / LIBRARY_NAME} exists but OpenNI2 failed to initialise: {error}; "
                f"reinstall {DEBIAN_PACKAGE} and libopenni2-0"
            ) from error
        # The bindings register unload() at exit: it destroys every handle still open at once,
        # then calls oniShutdown(), and with a driver thread still delivering (a camera left
        # open) that segfaults (seen here with the Dummy device). Cameras close themselves
        # safely (OpenNI2Camera.close); the process exit releases whatever is left.
        atexit.unregister(openni2.unload)
        logger.debug("OpenNI2 %s loaded from %s", openni2.get_version(), directory)
        return openni2
