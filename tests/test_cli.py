"""The command line is installed and lists every subcommand."""

import subprocess
import sys

from gearcosim.cli import COMMAND_MODULES, build_parser


def test_every_subcommand_is_registered():
    parser = build_parser()
    help_text = parser.format_help()
    for name in COMMAND_MODULES:  # module export_ssp -> command export-ssp, continue_ -> continue
        assert name.rstrip("_").replace("_", "-") in help_text


def test_console_script_runs():
    out = subprocess.run(
        [sys.executable, "-m", "gearcosim.cli", "--version"], capture_output=True, text=True, check=True
    )
    assert out.stdout.startswith("gearcosim ")
