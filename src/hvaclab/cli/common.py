"""
What every ``hvaclab`` command shares: the app, the exit contract, the output folder.

The exit contract is :func:`main`; the commands also share the console and the run's command line
and start time.

Only typer, the standard library and :mod:`hvaclab.progress` (standard library itself until a
step is shown) are imported here, so that ``hvaclab --help`` stays fast.
"""

from __future__ import annotations

import contextlib
import logging
import shlex
import sys
import time
import warnings
from pathlib import Path
from typing import Annotated

import typer

from hvaclab import progress
from hvaclab.errors import ConfigError, HvaclabError

#: Exit status of a success.
EXIT_OK = 0
#: Exit status of a run that completed with failures (named in its summary).
EXIT_FAILURES = 1
#: Exit status for bad input (as argparse and click use).
EXIT_BAD_INPUT = 2
#: Exit status of an interrupted run (128 + SIGINT, as shells report it).
EXIT_INTERRUPTED = 130

#: The commands' logger (one name for all of them: ``--verbose`` prints it before each line).
log = logging.getLogger("hvaclab.cli")

#: The command line and start time of the running command (set by :func:`main`).
RUN: dict = {"command_line": None, "started": None}

app = typer.Typer(
    name="hvaclab",
    help="A virtual lab for residential HVAC control.",
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)


def _version(value: bool):
    if value:
        from hvaclab import __version__

        print(f"hvaclab {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
    verbose: Annotated[
        bool,
        typer.Option(
            "--verbose", "-v", help="Log progress and libraries' warnings and messages to stderr."
        ),
    ] = False,
):
    """A virtual lab for residential HVAC control."""
    if verbose:
        _verbose_logging()
        progress.configure(verbose=True)


def started() -> float:
    """The running command's start time (:func:`time.perf_counter`; now outside :func:`main`).

    Returns
    -------
    float
        The start time. [s]
    """
    when = RUN.get("started")
    return when if when is not None else time.perf_counter()


def out_path(out: Path | None, command: str) -> Path:
    """The command's output folder: ``--out``, or ``results/<command>``.

    Parameters
    ----------
    out : Path or None
        The ``--out`` option.
    command : str
        The command's name.

    Returns
    -------
    Path
        The folder (not created).

    Raises
    ------
    ConfigError
        If the path exists and is not a folder.
    """
    path = out if out is not None else Path("results") / command
    if path.exists() and not path.is_dir():
        raise ConfigError(f"--out {path} exists and is not a folder")
    return path


def open_output(out_dir: Path, command: str):
    """The command's output folder, opened (created, staging made) before any work.

    An unwritable ``--out`` is then an ``error:`` line at once, not after the run.

    Parameters
    ----------
    out_dir : Path
        The folder (:func:`out_path`).
    command : str
        The command's name (recorded in the folder's manifest).

    Returns
    -------
    hvaclab.io.OutputFolder
        The opened folder; the command writes into its ``staging`` and commits it.
    """
    from hvaclab.io import OutputFolder

    return OutputFolder(out_dir, command).open()


def fail_if(failures: dict[str, str], console, what: str) -> None:
    """Name the failed parts of a completed run and exit with status 1.

    Parameters
    ----------
    failures : dict of str to str
        Message per failed part (none: nothing happens).
    console : rich.console.Console
        Where to print.
    what : str
        What the parts are, e.g. ``"controller(s)"``.
    """
    if not failures:
        return
    from rich.text import Text

    for name, message in failures.items():
        console.print(Text(f"failed: {name}: {message}"))
    console.print(Text(f"{len(failures)} {what} failed (exit status {EXIT_FAILURES})"))
    raise typer.Exit(EXIT_FAILURES)


def make_console():
    """A rich Console at least 130 columns wide.

    Returns
    -------
    rich.console.Console
        The commands' console.
    """
    import shutil

    from rich.console import Console

    # Tables stay readable when the output goes to a file or a narrow pipe.
    return Console(width=max(130, shutil.get_terminal_size((130, 24)).columns))


def model_design(path: Path, controller_id: str):
    """A model file as the design of a model-based controller (a Design with its source).

    Parameters
    ----------
    path : Path
        The ``--model`` file.
    controller_id : str
        The controller it is for.

    Returns
    -------
    hvaclab.design.Design
        The model file's design.
    """
    from hvaclab.design import model_file_design

    return model_file_design(path, controller_id)


def repeated_year_warning(source, period) -> None:
    """Say so when a period repeats its weather's year (``--repeat-weather``).

    Parameters
    ----------
    source : hvaclab.weather.Weather
        The weather file's data.
    period : hvaclab.weather.Weather
        The period cut from it.
    """
    if source.is_full_year and period.duration > len(source.data) * source.spacing:
        print(
            f"warning: the {period.duration / 86400:g}-day period repeats the year of "
            f"{source.name} (--repeat-weather)",
            file=sys.stderr,
        )


def need_pymodbus(command: str) -> None:
    """A missing extra is bad input: one ``error:`` line naming what to install.

    Parameters
    ----------
    command : str
        The command that needs it.

    Raises
    ------
    ConfigError
        If pymodbus is not installed.
    """
    import importlib.util

    if importlib.util.find_spec("pymodbus") is None:
        raise ConfigError(f"hvaclab {command} needs pymodbus: pip install 'hvaclab[hardware]'")


def need_mqtt() -> None:
    """paho-mqtt for ``--mqtt``: one ``error:`` line naming what to install if missing."""
    import importlib.util

    if importlib.util.find_spec("paho") is None:
        raise ConfigError("--mqtt needs paho-mqtt: pip install 'hvaclab[hardware]'")


def split_list(text: str, option: str) -> tuple[str, ...]:
    """
    The items of a comma-separated option value, stripped; an empty item is refused.

    Parameters
    ----------
    text : str
        The value given, e.g. ``"pi-hysteresis,mpc"``.
    option : str
        The option's name, for the message (``--controllers``).

    Raises
    ------
    ConfigError
        For an empty value or an empty item (``"a,,b"``, ``"a,"``).
    """
    items = tuple(item.strip() for item in text.split(","))
    if not all(items):
        raise ConfigError(
            f"{option} {text!r}: an empty item; expected a comma-separated list such as a,b"
        )
    return items


#: The folder of the hvaclab package: a warning issued by a module in it is hvaclab's own.
_PACKAGE = Path(__file__).resolve().parents[1]


def _own_warning(filename: str) -> bool:
    """
    Whether a warning was issued by one of hvaclab's modules (not a library's).

    Decided by the module's file lying in the hvaclab package's folder, not by a folder named
    ``hvaclab`` on its path: a clone named ``hvaclab`` with its ``.venv`` inside holds every
    library under such a folder.

    Parameters
    ----------
    filename : str
        The file :func:`warnings.showwarning` names.

    Returns
    -------
    bool
    """
    try:
        return Path(str(filename)).resolve().is_relative_to(_PACKAGE)
    except (OSError, ValueError):  # not a path (e.g. "<string>")
        return False


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Print hvaclab's warnings as ``warning: ...`` lines, log libraries' (``--verbose``)."""
    if _own_warning(filename):
        print(f"warning: {message}", file=sys.stderr)
        return
    text = warnings.formatwarning(message, category, filename, lineno, line).strip()
    logging.getLogger("py.warnings").warning("%s", " ".join(text.split()))


def _verbose_logging() -> None:
    """``--verbose``: progress and every library's messages and warnings to stderr."""
    root = logging.getLogger()
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(name)s: %(message)s"))
    handler.set_name("hvaclab-verbose")
    root.addHandler(handler)
    root.setLevel(logging.INFO)


@contextlib.contextmanager
def _quiet_libraries():
    """Keep libraries' warnings and log messages out of normal output while a command runs.

    Dask's "Port 8787 is already in use" is one; ``--verbose`` shows them. Restored when the
    command ends.
    """
    import os

    root = logging.getLogger()
    saved = (root.level, list(root.handlers), warnings.showwarning)
    quiet = logging.NullHandler()  # a handler on the root: logging's last resort stays silent
    root.addHandler(quiet)
    warnings.showwarning = _show_warning
    # Dask's own loggers print to stderr unless told otherwise (read when it is imported).
    os.environ.setdefault("DASK_DISTRIBUTED__LOGGING__DISTRIBUTED", "error")
    try:
        yield
    finally:
        warnings.showwarning = saved[2]
        for handler in list(root.handlers):
            if handler not in saved[1]:
                root.removeHandler(handler)
        root.setLevel(saved[0])


def main(argv: list[str] | None = None) -> int:
    """
    Entry point of the ``hvaclab`` console script.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: ``sys.argv[1:]``; none: ``--help``).

    Returns
    -------
    int
        Exit status: 0 success; 1 the run completed but some of its work failed (named in
        its summary); 2 bad input (one line ``error: ...`` on stderr); 130 interrupted
        (``interrupted`` on stderr, the output folder as it was).
    """
    args = list(sys.argv[1:] if argv is None else argv)
    if not args:
        args = ["--help"]
    _one_blas_thread()
    RUN.update(command_line=shlex.join(["hvaclab", *args]), started=time.perf_counter())
    try:
        with _quiet_libraries(), progress.session():
            status = _invoke(args)
    except KeyboardInterrupt:  # outside the command (typer turns those inside into 130)
        status = EXIT_INTERRUPTED
    finally:
        RUN.update(command_line=None, started=None)
    if status == EXIT_INTERRUPTED:
        print("interrupted", file=sys.stderr)
    return status


def console() -> None:
    """
    The ``hvaclab`` console script (and ``python -m hvaclab.cli``): :func:`main`, then exit.

    The process ends as soon as the command has: the exit handlers run (logging flushed, worker
    processes joined, temporary folders removed) and the output streams are flushed, but the
    interpreter is not torn down module by module, which took 0.4-0.6 s after a benchmark (the
    C libraries' and the modules' finalisation; nothing of it is the command's work). A normal
    exit instead where something may still need the interpreter: a profiler or tracer (its
    report is written at exit), a thread that is not a daemon (the interpreter would wait for
    it), or exit handlers that cannot be run this way.
    """
    import atexit
    import os
    import threading

    status = main()
    run_handlers = getattr(atexit, "_run_exitfuncs", None)
    others = [t for t in threading.enumerate() if t is not threading.main_thread()]
    if (
        run_handlers is None  # pragma: no cover - every CPython since 2.x has it
        or sys.getprofile() is not None
        or sys.gettrace() is not None
        or any(not t.daemon for t in others)
    ):
        sys.exit(status)
    run_handlers()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe: nothing more can reach it anyway
            pass
    os._exit(status)


#: Thread counts of the linear-algebra libraries in a command's process (unless set already).
_BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")


def _one_blas_thread() -> None:
    """
    One BLAS thread in the command's process, unless the user chose otherwise.

    Only if numpy is not loaded yet, when the setting still counts.

    A command's parallel work is by process (a benchmark's figure worker, Dask's workers);
    BLAS threads that wait spinning for a core another process holds slowed the benchmark's
    identification and designs by half, and a 48 h run's least squares are too small to
    gain from a second thread (the same times with one).
    """
    import os

    if "numpy" in sys.modules:
        return
    for name in _BLAS_THREADS:
        os.environ.setdefault(name, "1")


def _invoke(args: list[str]) -> int:
    try:
        status = app(args=args, prog_name="hvaclab", standalone_mode=False)
    except HvaclabError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        # A file we were asked to write could not be (read-only folder, disk full).
        print(f"error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "), file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as exc:
        # typer's (click's) own signals; typer may vendor click, so match them by shape.
        name = type(exc).__name__
        if name == "Exit":
            return int(getattr(exc, "exit_code", 0) or 0)
        if name == "Abort":
            return EXIT_INTERRUPTED
        if hasattr(exc, "format_message") and hasattr(exc, "exit_code"):
            message = " ".join(exc.format_message().split())
            print(f"error: {message}", file=sys.stderr)
            return EXIT_BAD_INPUT
        raise
    # Without standalone mode, typer returns an Exit's code (KeyboardInterrupt: 130) or the
    # command's return value (None).
    return status if isinstance(status, int) and not isinstance(status, bool) else EXIT_OK
