#!/usr/bin/env python3
"""Every command line of ctracc's programs that README.md and docs/*.md write out names only
subcommands and options the program has, as its own --help lists them: a renamed or removed
option cannot stay in the docs. Those that only read (ctraccd --check-config, ctracc model,
ctracc riccati) and name files of the repository are run as written and must exit 0. Code spans (`...`), fenced and indented code blocks are read;
an invocation is a program's name (also as a path, e.g. build/release/src/app/ctraccd) followed
by its words up to the end of the line or span, a pipe, `;`, `&&` or a `#` comment.

    doc_commands_test.py SOURCE_DIR BIN_DIR...
"""
import os
import re
import subprocess
import sys
import tempfile

PROGRAMS = ["ctraccd", "ctraccctl", "ctracc", "ctracc-plantd", "ctracc-scope"]
# What a doc may name on purpose that no program has (an example of an error).
DELIBERATE = {("ctraccctl", "bogus"), ("ctracc", "bogus"), ("ctraccctl", "--bogus")}


def help_words(argv):
    """(options, subcommands) of the CLI11 help of argv."""
    out = subprocess.run(argv + ["--help"], capture_output=True, text=True, check=False).stdout
    options, commands, section = set(), [], None
    for line in out.splitlines():
        if line.startswith("Options:"):
            section = "options"
            continue
        if line.startswith("Subcommands:"):
            section = "commands"
            continue
        if line and not line.startswith(" "):
            section = None
            continue
        if section == "options":
            m = re.match(r"^\s+(-[^ ]+)", line)
            if m:
                for name in m.group(1).split(","):
                    options.add(name.split("=")[0])
        elif section == "commands":
            m = re.match(r"^  ([a-z][a-z0-9-]*)\s", line)
            if m:
                commands.append(m.group(1))
    return options, commands


def snippets(text):
    """(line number, code) of every code span and code-block line of a markdown text."""
    in_fence = False
    for number, line in enumerate(text.splitlines(), 1):
        if line.lstrip().startswith("```"):
            in_fence = not in_fence
            continue
        if in_fence or line.startswith("    "):
            yield number, line
            continue
        for span in re.findall(r"`([^`]+)`", line):
            yield number, span


def invocations(code):
    """(program, words) of each invocation in a piece of code."""
    code = code.split(" #")[0]
    for part in re.split(r"\|\||&&|;|\s\|\s|\$\(", code):
        words = part.split()
        i = 0
        # What may stand before the program: sudo, exec, time, nice, VAR=value.
        while i < len(words) and (words[i] in ("sudo", "exec", "time", "nice", "$")
                                  or re.fullmatch(r"[A-Z_][A-Z0-9_]*=\S*", words[i])):
            i += 1
        if i < len(words):
            w = words[i]
            name = os.path.basename(w)
            if name in PROGRAMS and (w == name or "/" in w):
                yield name, words[i + 1:]


# The invocations that only read (a configuration checked, a model or the Riccati equation
# printed) or run offline (ctracc sim, compare: their --out/--out-dir sent to a scratch
# directory instead of the docs' paths) are also run as written, from the source directory, when
# every file they name is in the repository and they hold no placeholder: each must exit 0.
READ_ONLY = {("ctraccd", "--check-config"), ("ctracc", "model"), ("ctracc", "riccati"),
             ("ctracc", "compare"), ("ctracc", "sim")}


def doc_invocations(source, docs):
    """(doc relative to source, line number, code, program, words) of every invocation."""
    for doc in docs:
        with open(doc, encoding="utf-8") as f:
            text = f.read()
        rel = os.path.relpath(doc, source)
        for number, code in snippets(text):
            for program, words in invocations(code):
                yield rel, number, code, program, words


def run_as_written(source, docs, path, problems):
    ran = 0
    seen = set()
    for rel, number, code, program, words in doc_invocations(source, docs):
        kind = next((w for w in words if not w.startswith("-") or w == "--check-config"),
                    None)
        if (program, kind) not in READ_ONLY:
            continue
        args = [w.strip('"') for w in words]
        if any(re.search(r"[A-Z]{2,}|\.\.\.|[<>\[\]{}|*]", w) for w in args):
            continue  # a placeholder: FILE, Q1,..., [--json]
        outputs = {args[i + 1] for i, w in enumerate(args[:-1]) if w in ("--out", "--out-dir")}
        files = [w for w in args if (w.endswith((".yaml", ".urdf", ".csv")) or "/" in w)
                 and w not in outputs]
        if not files or not all(os.path.exists(os.path.join(source, w)) for w in files):
            continue
        key = (program, tuple(args))
        if key in seen:
            continue
        seen.add(key)
        with tempfile.TemporaryDirectory() as scratch:
            for i, w in enumerate(args[:-1]):
                if w in ("--out", "--out-dir"):
                    args[i + 1] = os.path.join(scratch, os.path.basename(args[i + 1]))
            result = subprocess.run([path[program]] + args, cwd=source,
                                    capture_output=True, text=True, check=False,
                                    timeout=120)
        ran += 1
        if result.returncode != 0:
            problems.append(f"{rel}:{number}: `{program} {' '.join(args)}` exited "
                            f"{result.returncode}: {result.stderr.strip()[:300]}")
    return ran


def main():
    source, bins = sys.argv[1], sys.argv[2:]
    path = {}
    for program in PROGRAMS:
        for d in bins:
            if os.path.exists(os.path.join(d, program)):
                path[program] = os.path.abspath(os.path.join(d, program))
    missing = [p for p in PROGRAMS if p not in path]
    if missing:
        print("no binary for " + ", ".join(missing) + " in " + " ".join(bins))
        return 1
    helps = {}

    def words_of(program, command):
        key = (program, command)
        if key not in helps:
            argv = [path[program]] + ([command] if command else [])
            helps[key] = help_words(argv)
        return helps[key]

    docs = [os.path.join(source, "README.md")] + sorted(
        os.path.join(source, "docs", f) for f in os.listdir(os.path.join(source, "docs"))
        if f.endswith(".md"))
    problems, checked = [], 0
    for rel, number, code, program, words in doc_invocations(source, docs):
        checked += 1
        options, commands = words_of(program, None)
        command = None
        takes_value = False
        for w in words:
            if w.startswith("-"):
                takes_value = "=" not in w
                continue
            if commands and command is None and not takes_value:
                if re.fullmatch(r"[a-z][a-z0-9-]*", w):
                    command = w
                break
            takes_value = False
        if command is not None:
            if command not in commands and (program, command) not in DELIBERATE:
                problems.append(f"{rel}:{number}: {program} has no command '{command}' "
                                f"(its commands: {' '.join(commands)}): {code.strip()}")
                continue
            sub_options, _ = words_of(program, command) if command in commands else (set(), [])
            options = options | sub_options
        for w in words:
            m = re.match(r"^(--[a-z][a-z0-9-]*)", w)
            if m and m.group(1) not in options and (program, m.group(1)) not in DELIBERATE:
                where = f"{program} {command}" if command else program
                problems.append(f"{rel}:{number}: {where} has no option {m.group(1)}: "
                                f"{code.strip()}")
    ran = run_as_written(source, docs, path, problems)
    for p in problems:
        print(p)
    print(f"{checked} invocations of {len(PROGRAMS)} programs in {len(docs)} files checked, "
          f"{ran} of them run as written, {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
