"""Every `sphlab ...` command the README shows is accepted by the CLI's parser (no run)."""
import os
import re
import shlex

from sphlab.cli import build_parser

README = os.path.join(os.path.dirname(__file__), os.pardir, "README.md")


def _commands():
    with open(README, encoding="utf-8") as fh:
        text = fh.read()
    for block in re.findall(r"```bash\n(.*?)```", text, re.S):
        for line in block.splitlines():
            line = line.split(" #")[0].strip()
            if line.startswith("sphlab "):
                yield shlex.split(line)[1:]


def test_readme_commands_parse():
    cmds = list(_commands())
    assert len(cmds) >= 8
    for argv in cmds:
        args, extra = build_parser().parse_known_args(argv)
        assert not extra or getattr(args, "sweep", False), argv     # only a sweep takes scene options
        if argv[0] == "calibrate" and hasattr(args, "alphas"):
            from sphlab.studies.calibrate import _floats
            assert all(v > 0 for v in _floats(args.alphas, "alphas", "J")), argv
