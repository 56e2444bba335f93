"""The docs name only what exists: commands, options, parameters, targets, fields, files, links.

Generic: the checks parse whatever ``README.md`` and ``docs/**/*.md`` say, so a later addition
to the docs is checked too.  What is parsed, and the fixed formats it relies on:

- *Command lines*: every line of a fenced code block (``\\`` continuations joined, ``# ...``
  comments dropped) and every inline code span, split at ``&&`` and ``;``, leading
  ``VAR=value`` assignments dropped.  ``crosswind ...`` (or ``python -m cw_ros.commands ...``):
  each subcommand and ``--option`` is looked up in the real argparse parser
  (``cw_ros.commands.build_parser``), level by level; ``a|b`` names alternatives.  ``ros2 run
  cw_ros NODE ...`` and ``NODE ...`` for an executable of ``setup.py``: NODE must be one; its
  ``--options`` before ``--ros-args`` must be in the module's ``build_parser()`` (a node without
  one takes none), and every ``-p [NODE:]NAME:=VALUE`` after it must be a parameter the node
  declares.  ``make TARGET``: a target of the ``Makefile``.  ``python FILE`` / ``python -m
  MODULE``: the file exists / the module imports.  ``ros2 launch cw_ros FILE``: in ``launch/``.
- *Parameter tables*: a Markdown table whose first header cell is ``parameter`` under a heading
  that is one node name in backticks (``### `wind_stats```); one parameter per row, its name
  in backticks in the first cell and its default in backticks in the second (read as YAML:
  ``""``, ``1.0``, ``8080``).  Checked against the parameters the node really declares — every
  executable's node classes are built in-process with rclpy and listed — both ways (every
  declared parameter documented), with the default's value and type.
- *Message tables*: a table whose first header cell is ``field`` under a heading that is a
  message name in backticks: its rows (name, then type in backticks, ``= value`` for a
  constant) equal the fields and constants of ``msg_defs/cw_msgs/msg/NAME.msg``.
- *Paths*: a word in code whose first component is a top-level entry of the repository
  (``config/...``, ``cw_ros/...``) names a file or folder that exists (from the repository
  root; ``<x>`` and ``*`` match anything; ``FILE::name`` also needs the function); a dotted
  ``cw_ros.x.y`` imports (attribute included).  *Links*: every relative Markdown link and
  image exists (from the linking file), with its ``#anchor`` a heading there.
"""

import argparse
import ast
import importlib
import importlib.util
import inspect
import pathlib
import re
import runpy
import shlex
import subprocess
import sys
from unittest import mock

import pytest
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
DOCS = sorted([ROOT / "README.md", *ROOT.glob("docs/**/*.md")])

#: Parameters every node gets to start in-process: a site for the nodes that need one, and
#: port 0 for the servers (a fixed port may be taken).  Their defaults are not compared.
# parameters a node needs to start (surface_generator builds nothing until it is spun)
START_PARAMETERS = {"site_file": "config/sites/demo_viaduct.yaml", "port": 0,
                    "out_dir": "out/test_docs_surfaces"}


# -- reading the docs ---------------------------------------------------------------------------

FENCE = re.compile(r"^```.*?$(.*?)^```\s*$", re.M | re.S)
SPAN = re.compile(r"(?<!`)`([^`]+)`(?!`)")
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


class Doc:
    """One Markdown file: its fenced blocks, inline code spans, tables and links, with lines."""

    def __init__(self, path):
        self.path = path
        self.name = str(path.relative_to(ROOT))
        self.text = path.read_text(encoding="utf-8")

    def line_of(self, offset, text=None):
        return (self.text if text is None else text).count("\n", 0, offset) + 1

    def blocks(self):
        """(line, command) of every logical line in fenced code blocks."""
        out = []
        for m in FENCE.finditer(self.text):
            start = self.line_of(m.start(1))
            pending, first = "", None
            for i, raw in enumerate(m.group(1).split("\n")):
                line = re.sub(r"(^|\s)#.*$", "", raw).rstrip()
                if first is None:
                    first = start + i
                if line.endswith("\\"):
                    pending += line[:-1] + " "
                    continue
                pending += line
                if pending.strip():
                    out.append((first, pending.strip()))
                pending, first = "", None
        return out

    def prose(self):
        """The text with fenced blocks blanked (line numbers kept)."""
        return FENCE.sub(lambda m: "\n" * m.group(0).count("\n"), self.text)

    def spans(self):
        """(line, text) of every inline code span (a span may wrap lines)."""
        prose = self.prose()
        return [(self.line_of(m.start(), prose),
                 m.group(1).replace("\n", " ").replace("\\|", "|"))
                for m in SPAN.finditer(prose)]

    def links(self):
        prose = self.prose()
        return [(self.line_of(m.start(), prose), m.group(1)) for m in LINK.finditer(prose)]

    def tables(self):
        """(heading, line, header cells, rows of (line, cells)) of every Markdown table."""
        out, heading, lines = [], "", self.text.split("\n")
        in_fence, i = False, 0
        while i < len(lines):
            line = lines[i]
            if line.startswith("```"):
                in_fence = not in_fence
            elif not in_fence and line.startswith("#"):
                heading = line.lstrip("#").strip()
            elif (not in_fence and line.startswith("|") and i + 1 < len(lines)
                  and re.match(r"^\|(\s*:?-+:?\s*\|)+\s*$", lines[i + 1])):
                header, rows, j = cells(line), [], i + 2
                while j < len(lines) and lines[j].startswith("|"):
                    rows.append((j + 1, cells(lines[j])))
                    j += 1
                out.append((heading, i + 1, header, rows))
                i = j
                continue
            i += 1
        return out

    def headings(self):
        """GitHub's anchors of the headings (lower case, punctuation dropped, spaces to -)

        and the ids of explicit ``<a id>`` anchors.
        """
        anchors, seen, in_fence = set(), {}, False
        for line in self.text.split("\n"):
            if line.startswith("```"):
                in_fence = not in_fence
            elif not in_fence and re.match(r"^#{1,6} ", line):
                slug = re.sub(r"[^\w\- ]", "", line.lstrip("#").strip().lower()).replace(" ", "-")
                n = seen.get(slug, 0)
                seen[slug] = n + 1
                anchors.add(slug if n == 0 else f"{slug}-{n}")
            elif not in_fence:   # explicit HTML anchors (<a id="name"></a>) are targets too
                anchors.update(re.findall(r'<a\s+(?:id|name)="([^"]+)"', line))
        return anchors


def cells(line):
    """Cells of a table row (``\\|`` inside a cell is a literal bar)."""
    parts = re.split(r"(?<!\\)\|", line.strip().strip("|"))
    return [p.strip().replace("\\|", "|") for p in parts]


def backticked(cell):
    """The text of a cell that is exactly one code span, else None."""
    m = re.fullmatch(r"`([^`]+)`", cell.strip())
    return m.group(1) if m else None


def all_docs():
    return [Doc(p) for p in DOCS]


def command_lines():
    """(doc name, line, words) of every command in code, split at && and ;."""
    out = []
    for doc in all_docs():
        for line, text in doc.blocks() + doc.spans():
            for part in re.split(r"&&|;", text):
                try:
                    words = shlex.split(part, posix=True)
                except ValueError:
                    words = part.split()
                while words and re.match(r"^[A-Z_][A-Z0-9_]*=", words[0]):
                    words = words[1:]        # VAR=value before the command
                if words:
                    out.append((doc.name, line, words))
    return out


# -- what exists ---------------------------------------------------------------------------------

def setup_entry_points():
    """{executable: "module:function"} from ``setup.py``'s console_scripts, as setup() gets it."""
    captured = {}
    with mock.patch("setuptools.setup", lambda **kw: captured.update(kw)):
        runpy.run_path(str(ROOT / "setup.py"), run_name="__main__")
    scripts = captured["entry_points"]["console_scripts"]
    return dict((s.split("=")[0].strip(), s.split("=")[1].strip()) for s in scripts)


def make_targets():
    text = (ROOT / "Makefile").read_text()
    return set(re.findall(r"^([A-Za-z_][\w.-]*)\s*:(?!=)", text, re.M))


def subparsers_of(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices
    return None


def leaves(parser):
    subs = subparsers_of(parser)
    if not subs:
        return [parser]
    return [leaf for p in subs.values() for leaf in leaves(p)]


def top_level_names():
    listed = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"],
                            cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return {line.split("/")[0] for line in listed.splitlines() if line}


@pytest.fixture(scope="module")
def entry_points():
    return setup_entry_points()


def node_classes(module):
    """The rclpy node classes a node module defines or imports (not rclpy's own)."""
    from rclpy.node import Node
    from cw_ros.nodes.lifecycle import ManagedNode
    return [c for c in vars(module).values()
            if inspect.isclass(c) and issubclass(c, Node) and c is not ManagedNode
            and not c.__module__.startswith("rclpy")]


@pytest.fixture(scope="module")
def declared(ros_workspace, entry_points):
    """{executable: {node name: {parameter: default}}} of every executable, built in-process.

    rclpy's own parameters (those of a bare node) are left out.  One rclpy context for all.
    """
    import rclpy
    args = ["test_docs", "--ros-args"]
    for name, value in START_PARAMETERS.items():
        args += ["-p", f"{name}:={value}"]
    rclpy.init(args=args)
    try:
        bare = rclpy.create_node("test_docs_bare")
        own = set(bare.list_parameters([], 0).names)
        bare.destroy_node()
        by_class, out = {}, {}
        for exe, target in entry_points.items():
            module = importlib.import_module(target.split(":")[0])
            out[exe] = {}
            for cls in node_classes(module):
                if cls not in by_class:
                    node = cls()
                    try:
                        if hasattr(node, "trigger_configure"):   # a managed node declares
                            node.trigger_configure()              # in configure (not active:
                                                                  # surface_generator builds
                                                                  # only once activated)
                        names = node.list_parameters([], 0).names
                        by_class[cls] = (node.get_name(), {
                            n: node.get_parameter(n).value for n in names if n not in own})
                    finally:
                        node.destroy_node()
                name, params = by_class[cls]
                out[exe].setdefault(name, {}).update(params)
        yield out, own
    finally:
        rclpy.try_shutdown()


# -- the checks ----------------------------------------------------------------------------------

def test_the_docs_are_found():
    names = {p.relative_to(ROOT).as_posix() for p in DOCS}
    assert {"README.md", "docs/operator.md", "docs/integrator.md", "docs/engineer.md"} <= names


def check_argparse(parser, words, where):
    """Errors for the subcommands and --options of ``words`` not in ``parser`` (by levels)."""
    errors, current = [], [parser]
    for raw in words:
        for word in re.sub(r"[\[\]()]", " ", raw).split():
            if word in ("|", "...") or re.fullmatch(r"-\d.*", word):
                continue
            if word.startswith("-"):
                option = word.split("=")[0]
                if not any(option in p._option_string_actions for p in current):
                    errors.append(f"{where}: {option} is not an option of "
                                  f"{' / '.join(p.prog for p in current)}")
                continue
            subs = [subparsers_of(p) for p in current]
            if not any(subs):
                continue                              # a positional value
            if re.fullmatch(r"[A-Z][A-Z0-9_.]*", word):   # a placeholder (COMMAND)
                current = [leaf for p in current for leaf in leaves(p)]
                continue
            chosen = []
            for alternative in word.split("|"):
                found = [s[alternative] for s in subs if s and alternative in s]
                if not found:
                    errors.append(f"{where}: {alternative!r} is not a subcommand of "
                                  f"{' / '.join(p.prog for p in current)}")
                chosen += found
            if not chosen:
                break
            current = chosen
    return errors


def test_crosswind_commands_and_options_exist():
    """Every ``crosswind`` subcommand and option in the docs is in the real parser."""
    from cw_ros.commands import build_parser
    parser, errors, checked = build_parser(), [], 0
    for doc, line, words in command_lines():
        if words[0] == "crosswind":
            rest = words[1:]
        elif words[:3] == ["python", "-m", "cw_ros.commands"]:
            rest = words[3:]
        else:
            continue
        if rest:
            checked += 1
            errors += check_argparse(parser, rest, f"{doc}:{line}: {' '.join(words)[:60]}")
    assert checked >= 10, "the docs name fewer crosswind commands than expected: parsing broke?"
    assert not errors, "\n".join(errors)


def node_command(words, entry_points):
    """(executable, its arguments) of ``ros2 run cw_ros EXE ...`` or ``EXE ...``, else None."""
    if words[:2] == ["ros2", "run"] and len(words) < 3:   # "ros2 run" named in prose
        return None
    if words[:2] == ["ros2", "run"]:
        return (words[3] if len(words) > 3 else None), words[4:], words[2]
    if words[0] in entry_points and len(words) > 1:
        return words[0], words[1:], "cw_ros"
    return None


def test_node_commands_exist_with_their_options_and_parameters(entry_points, declared):
    """``ros2 run cw_ros NODE``: NODE is an executable; its options and -p parameters exist."""
    nodes, own = declared
    errors, checked = [], 0
    for doc, line, words in command_lines():
        found = node_command(words, entry_points)
        if found is None:
            continue
        exe, args, package = found
        where = f"{doc}:{line}: {' '.join(words)[:70]}"
        if exe is None or re.fullmatch(r"<[^>]*>|[A-Z][A-Z0-9_]*", exe):
            continue                                  # a placeholder: ros2 run cw_ros NODE
        if package != "cw_ros" or exe not in entry_points:
            errors.append(f"{where}: {package} {exe} is not an executable of setup.py "
                          f"({', '.join(sorted(entry_points))})")
            continue
        checked += 1
        args = [a for a in (w.strip("[]()") for w in args) if a]
        split = args.index("--ros-args") if "--ros-args" in args else len(args)
        module = importlib.import_module(entry_points[exe].split(":")[0])
        build = getattr(module, "build_parser", None)
        if build is not None:
            errors += check_argparse(build(), args[:split], where)
        else:
            errors += [f"{where}: {exe} takes no option {a}" for a in args[:split]
                       if a.startswith("--")]
        ros = args[split:]
        for i, arg in enumerate(ros):
            if arg == "-p" and i + 1 < len(ros) and ":=" in ros[i + 1]:
                target = ros[i + 1].split(":=")[0]
                node, _, name = target.rpartition(":")
                params = {n: p for n, p in nodes[exe].items() if not node or n == node}
                if node and not params:
                    errors.append(f"{where}: {exe} runs no node {node!r} "
                                  f"({', '.join(nodes[exe]) or 'none'})")
                elif name not in own and not any(name in p for p in params.values()):
                    errors.append(f"{where}: parameter {name!r} is not declared by "
                                  f"{', '.join(params) or exe}")
    assert checked >= 5, "the docs name fewer node commands than expected: parsing broke?"
    assert not errors, "\n".join(errors)


def test_make_targets_exist():
    targets, errors, checked = make_targets(), [], 0
    for doc, line, words in command_lines():
        if words[0] != "make":
            continue
        for word in words[1:]:
            if "=" in word or word.startswith("-"):
                continue                         # VAR=value, options
            checked += 1
            if word not in targets:
                errors.append(f"{doc}:{line}: make {word}: no such target "
                              f"({', '.join(sorted(targets))})")
    assert checked >= 5
    assert not errors, "\n".join(errors)


def test_python_scripts_modules_and_launch_files_exist():
    errors = []
    for doc, line, words in command_lines():
        where = f"{doc}:{line}: {' '.join(words)[:60]}"
        if words[0] in ("python", "python3") and len(words) > 1:
            if words[1] == "-m" and len(words) > 2:
                try:
                    spec = importlib.util.find_spec(words[2])
                except ModuleNotFoundError:
                    spec = None
                if spec is None:
                    errors.append(f"{where}: no module {words[2]}")
            elif not words[1].startswith("-") and not (ROOT / words[1]).is_file():
                errors.append(f"{where}: no file {words[1]}")
        elif words[:3] == ["ros2", "launch", "cw_ros"] and len(words) > 3:
            if not (ROOT / "launch" / words[3]).is_file():
                errors.append(f"{where}: no launch file launch/{words[3]}")
    assert not errors, "\n".join(errors)


def parameter_tables():
    """(doc, line, node name, [(line, name, default text)]) of every parameter table."""
    out = []
    for doc in all_docs():
        for heading, line, header, rows in doc.tables():
            if header[0].lower() != "parameter":
                continue
            node = backticked(heading)
            assert node, (f"{doc.name}:{line}: a parameter table must be under a heading that "
                          f"is one node name in backticks, not {heading!r}")
            entries = []
            for row_line, row in rows:
                name = backticked(row[0])
                default = backticked(row[1]) if len(row) > 1 else None
                assert name and default is not None, (
                    f"{doc.name}:{row_line}: a parameter row needs `name` | `default` | ..., "
                    f"got {row[:2]}")
                entries.append((row_line, name, default))
            out.append((doc.name, line, node, entries))
    return out


def test_parameter_tables_equal_the_declared_parameters(declared):
    """Each table lists exactly what its node declares, with the declared default and type."""
    nodes, _ = declared
    by_node = {}
    for per_exe in nodes.values():
        for name, params in per_exe.items():
            by_node.setdefault(name, {}).update(params)
    tables = parameter_tables()
    assert len(tables) >= 5, "fewer parameter tables than nodes with parameters"
    errors, documented = [], {}
    for doc, line, node, entries in tables:
        if node not in by_node:
            errors.append(f"{doc}:{line}: no executable of setup.py runs a node {node!r} "
                          f"({', '.join(sorted(by_node))})")
            continue
        params = by_node[node]
        names = [name for _, name, _ in entries]
        documented.setdefault(node, set()).update(names)
        for row_line, name, default in entries:
            if name not in params:
                errors.append(f"{doc}:{row_line}: {node} declares no parameter {name!r}")
                continue
            if name in START_PARAMETERS:
                continue
            value, actual = yaml.safe_load(default), params[name]
            if value is None:
                value = ""
            if type(value) is not type(actual) or value != actual:
                errors.append(f"{doc}:{row_line}: {node} {name}: documented default "
                              f"{default} ({type(value).__name__}), declared {actual!r} "
                              f"({type(actual).__name__})")
        missing = set(params) - set(names)
        if missing:
            errors.append(f"{doc}:{line}: {node} table lacks {', '.join(sorted(missing))}")
    for node, params in by_node.items():
        if params and node not in documented:
            errors.append(f"node {node!r} declares {', '.join(sorted(params))}, but no docs "
                          "table documents them (### `NAME` with a parameter table)")
    assert not errors, "\n".join(errors)


def message_definition(name):
    """{field or constant: type text} of ``msg_defs/cw_msgs/msg/NAME.msg``."""
    path = ROOT / "msg_defs" / "cw_msgs" / "msg" / f"{name}.msg"
    out = {}
    for raw in path.read_text().splitlines():
        line = raw.split("#")[0].strip()
        if not line:
            continue
        kind, rest = line.split(None, 1)
        if "=" in rest:
            constant, value = (s.strip() for s in rest.split("=", 1))
            out[constant] = f"{kind} = {value}"
        else:
            out[rest.split()[0]] = kind
    return out


def test_message_tables_equal_the_message_files():
    messages = {p.stem for p in (ROOT / "msg_defs" / "cw_msgs" / "msg").glob("*.msg")}
    errors, seen = [], set()
    for doc in all_docs():
        for heading, line, header, rows in doc.tables():
            if header[0].lower() != "field":
                continue
            name = backticked(heading)
            if name not in messages:
                errors.append(f"{doc.name}:{line}: field table under {heading!r}, which is not "
                              f"a message of msg_defs/cw_msgs/msg ({', '.join(sorted(messages))})")
                continue
            seen.add(name)
            definition, listed = message_definition(name), set()
            for row_line, row in rows:
                field = backticked(row[0])
                kind = re.sub(r"`", "", row[1]).strip() if len(row) > 1 else ""
                listed.add(field)
                if field not in definition:
                    errors.append(f"{doc.name}:{row_line}: {name} has no field {row[0]}")
                elif kind != definition[field]:
                    errors.append(f"{doc.name}:{row_line}: {name}.{field} is "
                                  f"{definition[field]!r}, the docs say {kind!r}")
            missing = set(definition) - listed
            if missing:
                errors.append(f"{doc.name}:{line}: {name} table lacks {', '.join(sorted(missing))}")
    undocumented = messages - seen
    assert not undocumented, f"messages without a field table: {sorted(undocumented)}"
    assert not errors, "\n".join(errors)


def path_words():
    """(doc, line, word) of every word in code that could name something of the repository."""
    out = []
    for doc in all_docs():
        for line, text in doc.blocks() + doc.spans():
            for word in text.split():
                word = word.strip("[](),;'\"").rstrip(".:").rpartition(":=")[2]
                if word:
                    out.append((doc.name, line, word))
    return out


def test_named_files_and_folders_exist():
    top = top_level_names()
    errors, checked = [], 0
    for doc, line, word in path_words():
        path, _, function = word.partition("::")
        first = path.split("/")[0]
        if "/" not in path or first not in top or "://" in path:
            continue
        checked += 1
        pattern = re.sub(r"<[^>]*>", "*", path)
        matches = list(ROOT.glob(pattern.rstrip("/"))) if "*" in pattern else (
            [ROOT / pattern] if (ROOT / pattern).exists() else [])
        if not matches:
            errors.append(f"{doc}:{line}: {word}: no such file or folder")
        elif function:
            tree = ast.parse(matches[0].read_text())
            names = {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
            if function not in names:
                errors.append(f"{doc}:{line}: {word}: no function {function} in {path}")
    assert checked >= 30, "the docs name fewer paths than expected: parsing broke?"
    assert not errors, "\n".join(errors)


def test_named_python_modules_and_attributes_exist(ros_workspace):
    errors, checked = [], 0
    for doc, line, word in path_words():
        m = re.match(r"^(cw_ros(?:\.\w+)+)", word)
        if not m or re.search(r"\.(py|yaml|json|md|npz|msg|txt|png|mcap)$", m.group(1)):
            continue                          # not a module: a file name (cw_ros.launch.py)
        checked += 1
        parts, obj = m.group(1).split("."), None
        for i in range(len(parts), 0, -1):
            try:
                obj = importlib.import_module(".".join(parts[:i]))
            except ModuleNotFoundError:
                continue
            for attr in parts[i:]:
                obj = getattr(obj, attr, None)
            break
        if obj is None:
            errors.append(f"{doc}:{line}: {m.group(1)} does not import")
    assert checked >= 10
    assert not errors, "\n".join(errors)


def test_links_and_anchors_exist():
    docs = {d.path.resolve(): d for d in all_docs()}
    errors = []
    for doc in docs.values():
        for line, target in doc.links():
            if re.match(r"^[a-z]+:", target):
                continue                                  # http:, mailto:
            file, _, anchor = target.partition("#")
            path = (doc.path.parent / file).resolve() if file else doc.path.resolve()
            if not path.exists():
                errors.append(f"{doc.name}:{line}: link to {target}: no such file")
            elif anchor:
                linked = docs.get(path) or (Doc(path) if path.suffix == ".md" else None)
                if linked is None or anchor not in linked.headings():
                    errors.append(f"{doc.name}:{line}: link to {target}: no heading #{anchor}")
    assert not errors, "\n".join(errors)


if __name__ == "__main__":  # pragma: no cover - python test/test_docs.py runs it alone
    sys.exit(pytest.main([__file__, "-q", "-p", "no:cacheprovider"]))
