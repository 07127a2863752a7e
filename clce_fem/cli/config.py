"""Run configuration files: ``--config run.toml`` for every command, and the ``run.toml`` written
back into an output folder so that a run can be repeated exactly.

A configuration file is flat TOML whose keys are the command's option names, with dashes or
underscores (``twist-density = 9`` or ``twist_density = 9``), in the options' units (mm, kPa,
deg/mm, nm)::

    alignment = "twisted"
    hand = "left"
    pmax = 60.0        # kPa
    mesh = "coarse"
    no-tip-load = false

Options given on the command line override the file. An unknown key, a value of the wrong type
or outside the option's choices gives one line naming the key (and the closest known key) and
exit code 2, like every other bad input.

Examples
--------
>>> import tempfile
>>> from pathlib import Path
>>> from clce_fem.cli.parsers import membrane_parser
>>> with tempfile.TemporaryDirectory() as tmp:
...     _ = (Path(tmp) / "run.toml").write_text('alignment = "twisted"\\npmax = 60.0\\n')
...     args = membrane_parser().parse_args(["--config", f"{tmp}/run.toml", "--pmax", "40"])
>>> args.alignment, args.pmax  # the command line overrides the file
('twisted', 40.0)
"""

from __future__ import annotations

import argparse
import difflib
import os
import sys
import tomllib
from pathlib import Path

from clce_fem.output.runtoml import toml_value

#: Options that are never written back (``config`` itself; ``help``).
_SKIP: frozenset[str] = frozenset({"config", "help"})


def _fail(message: str) -> None:
    print(f"error: {message}", file=sys.stderr)
    raise SystemExit(2)


def add_config_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--config FILE`` to ``parser`` (once).

    Examples
    --------
    >>> import argparse
    >>> from clce_fem.cli.config import add_config_argument
    >>> parser = argparse.ArgumentParser()
    >>> add_config_argument(parser)
    >>> add_config_argument(parser)  # already there: nothing added
    >>> [a.dest for a in parser._actions]
    ['help', 'config']
    """
    if any("--config" in a.option_strings for a in parser._actions):
        return
    parser.add_argument("--config", metavar="FILE",
                        help="TOML file of options (keys = option names, same units); "
                             "options on the command line override it")


def _options(parser: argparse.ArgumentParser) -> dict[str, argparse.Action]:
    """The parser's optional arguments by destination name (``twist_density``)."""
    return {a.dest: a for a in parser._actions
            if a.option_strings and a.dest not in _SKIP and a.dest != argparse.SUPPRESS}


def _convert(key: str, value, action: argparse.Action, source: str):
    """``value`` from the file checked and converted like the command line would."""
    if action.nargs in ("+", "*") and isinstance(value, list):
        return [_convert(key, v, argparse.Action([], key, type=action.type,
                                                 choices=action.choices), source)
                for v in value]
    if isinstance(value, dict | list):
        _fail(f"{source}: key '{key}' must be a single value, not a "
              f"{'table' if isinstance(value, dict) else 'list'}")
    if isinstance(action, argparse._StoreTrueAction | argparse._StoreFalseAction):
        if not isinstance(value, bool):
            _fail(f"{source}: key '{key}' must be true or false, not {value!r}")
        return value
    if isinstance(value, bool):
        _fail(f"{source}: key '{key}' takes a value, not {str(value).lower()}")
    try:
        converted = action.type(value) if action.type is not None else value
    except (TypeError, ValueError):
        _fail(f"{source}: key '{key}' = {value!r} is not a valid "
              f"{getattr(action.type, '__name__', 'value')}")
    if action.type is int and isinstance(value, float) and value != int(value):
        _fail(f"{source}: key '{key}' = {value!r} must be an integer")
    if action.choices is not None and converted not in action.choices:
        allowed = " | ".join(str(c) for c in action.choices)
        _fail(f"{source}: key '{key}' = {value!r} is not allowed: choose {allowed}")
    return converted


def load_config(path: str | os.PathLike, parser: argparse.ArgumentParser) -> dict:
    """The options of a TOML file for a parser.

    Parameters
    ----------
    path : path
        The flat TOML file (keys: the option names, dashes or underscores).
    parser : argparse.ArgumentParser
        The command's parser: the keys, types and choices.

    Returns
    -------
    dict
        ``{dest: value}``, converted as the command line would.

    Raises
    ------
    SystemExit
        Code 2 after one line on stderr: a bad file, an unknown key, a bad value.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from clce_fem.cli.config import load_config
    >>> from clce_fem.cli.parsers import membrane_parser
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = (Path(tmp) / "run.toml").write_text("twist-density = 9\\nno-paths = true\\n")
    ...     load_config(Path(tmp) / "run.toml", membrane_parser())
    {'twist_density': 9.0, 'no_paths': True}
    """
    source = os.fspath(path)
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except OSError as err:
        _fail(f"cannot read the configuration {source}: {err.strerror}")
    except tomllib.TOMLDecodeError as err:
        _fail(f"{source} is not valid TOML: {err}")
    except UnicodeDecodeError as err:  # TOML is UTF-8 text; this is not
        _fail(f"{source} is not valid TOML: not UTF-8 text (byte {err.start})")
    actions = _options(parser)
    names = sorted({n for a in actions.values() for n in (a.dest, a.dest.replace("_", "-"))})
    out = {}
    for key, value in _without_old_defaults(data).items():
        dest = key.replace("-", "_")
        if isinstance(value, dict):
            _fail(f"{source}: key '{key}' is a table; the file is flat: write its keys "
                  f"({', '.join(value) or 'none'}) at the top, without [{key}]")
        if dest not in actions:
            close = difflib.get_close_matches(key, names, n=1, cutoff=0.6)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            _fail(f"{source}: unknown key '{key}'{hint} (keys are the option names, "
                  f"see --help)")
        out[dest] = _convert(key, value, actions[dest], source)
    return out


def parse_args_with_config(parser: argparse.ArgumentParser, argv: list[str] | None = None,
                           namespace: argparse.Namespace | None = None) -> argparse.Namespace:
    """``parser.parse_args(argv)`` where ``--config FILE`` (if given) supplies the defaults.

    The options on the command line override the file; the parser's own defaults are restored
    afterwards.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser (``--config`` is added if missing).
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``).
    namespace : argparse.Namespace, optional
        Passed to ``parse_args``.

    Returns
    -------
    argparse.Namespace
        Its ``config``: the file's path (or None).

    Examples
    --------
    >>> from clce_fem.cli.config import parse_args_with_config
    >>> from clce_fem.cli.parsers import membrane_parser
    >>> args = parse_args_with_config(membrane_parser(), ["--pmax", "40"])
    >>> args.pmax, args.config
    (40.0, None)
    """
    add_config_argument(parser)
    argv = sys.argv[1:] if argv is None else list(argv)
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--config")
    known, _ = pre.parse_known_args(argv)
    if known.config:
        defaults = load_config(known.config, parser)
        saved = {d: a.default for d, a in _options(parser).items()}
        parser.set_defaults(**defaults)
        try:
            return argparse.ArgumentParser.parse_args(parser, argv, namespace)
        finally:
            parser.set_defaults(**saved)
    return argparse.ArgumentParser.parse_args(parser, argv, namespace)


def config_text(args: argparse.Namespace, parser: argparse.ArgumentParser | None = None,
                header: str = "") -> str:
    """The TOML of the effective options.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    parser : argparse.ArgumentParser, optional
        Only its options, in its order, each with its help as a comment.
    header : str
        Comment lines on top.

    Returns
    -------
    str
        Dashed keys; options left unset (None) are written as comments.

    Examples
    --------
    >>> import argparse
    >>> from clce_fem.cli.config import config_text
    >>> print(config_text(argparse.Namespace(alignment="twisted", pmax=60.0, theta0=None)))
    alignment = "twisted"
    pmax = 60.0
    # theta0 = (unset: default)
    <BLANKLINE>
    """
    values = vars(args)
    if parser is not None:
        actions = _options(parser)
        keys = [d for d in actions if d in values]
    else:
        actions, keys = {}, [k for k in values if k not in _SKIP]
    lines = [f"# {line}" for line in header.splitlines()] if header else []
    for dest in keys:
        key, value = dest.replace("_", "-"), values[dest]
        helptext = getattr(actions.get(dest), "help", None)
        comment = f"  # {helptext}" if helptext and helptext != argparse.SUPPRESS else ""
        if value is None:
            lines.append(f"# {key} = (unset: default){comment}")
        elif isinstance(value, bool | int | float | str | list | tuple):
            lines.append(f"{key} = {toml_value(value)}{comment}")
    return "\n".join(lines) + "\n"


def write_config(args: argparse.Namespace, outdir: str | os.PathLike,
                 parser: argparse.ArgumentParser | None = None,
                 name: str = "run.toml") -> Path:
    """Write the effective options as ``outdir/run.toml`` (atomically).

    ``--config outdir/run.toml`` repeats the run exactly.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    outdir : path
        The run folder, made if missing.
    parser : argparse.ArgumentParser, optional
        See :func:`config_text`.
    name : str
        The file name.

    Returns
    -------
    Path

    Examples
    --------
    >>> import argparse, tempfile
    >>> from clce_fem.cli.config import write_config
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_config(argparse.Namespace(pmax=60.0), tmp)
    ...     path.name, path.read_text().splitlines()[-1]
    ('run.toml', 'pmax = 60.0')
    """
    from clce_fem.output.tables import atomic_write

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / name
    header = f"Effective options of this run: repeat it with the same command and\n" \
             f"  --config {path}"
    atomic_write(path, config_text(args, parser, header))
    return path


#: Values that earlier versions wrote into every run.toml, used or not: the twisted fibre's
#: hand and twist density (now refused on another fibre, where they change nothing).
_OLD_DEFAULTS: dict[str, object] = {"hand": "right", "twist-density": 18.0}


def _without_old_defaults(data: dict) -> dict:
    """``data`` without the old defaults of parameters its alignment has no use for."""
    from clce_fem.model import presets
    from clce_fem.model.params import ONLY_FOR

    sample = presets.SAMPLES.get(data.get("alignment", "twisted"), {})
    alignment = sample.get("alignment", "twisted")
    return {k: v for k, v in data.items()
            if not (_OLD_DEFAULTS.get(k.replace("_", "-")) == v
                    and alignment not in ONLY_FOR[k.replace("-", "_")])}

