"""Fill in a template: every `${NAME}` becomes the value given as NAME=VALUE; print the result.

    python .ci/slurm/render.py .ci/slurm/slurm.conf.in STATE=/tmp/slurm-ci ... >slurm.conf

Lines of the template that start with `##` are notes on the template and are left out. A
placeholder without a value, a value without a placeholder, or a malformed `$` stops with exit
status 2, so that a half-filled file is never written silently. Values may span lines.
"""

import string
import sys
from pathlib import Path


def render(template: str, values: dict[str, str]) -> str:
    body = "".join(line for line in template.splitlines(keepends=True) if not line.startswith("##"))
    tpl = string.Template(body)
    used = {
        m.group("named") or m.group("braced")
        for m in tpl.pattern.finditer(body)
        if m.group("named") or m.group("braced")
    }
    missing = sorted(used - set(values))
    if missing:
        raise ValueError(f"no value given for {', '.join(missing)}")
    unused = sorted(set(values) - used)
    if unused:
        raise ValueError(f"no placeholder for {', '.join(unused)}")
    return tpl.substitute(values)


def main(argv: list[str]) -> int:
    if not argv:
        print("usage: render.py TEMPLATE [NAME=VALUE...]", file=sys.stderr)
        return 2
    values = {}
    for arg in argv[1:]:
        name, eq, value = arg.partition("=")
        if not eq or not name.isidentifier():
            print(f"render.py: not NAME=VALUE: {arg!r}", file=sys.stderr)
            return 2
        values[name] = value
    try:
        out = render(Path(argv[0]).read_text(), values)
    except ValueError as err:
        print(f"render.py: {argv[0]}: {err}", file=sys.stderr)
        return 2
    sys.stdout.write(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
