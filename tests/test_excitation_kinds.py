"""The excitations' names: the ones the designer makes, and the ones ``--excitation`` offers."""

from __future__ import annotations

import argparse
import subprocess
import sys

import pytest

from identification import input_design
from identification.excitation_kinds import KINDS
from tasrobot.excitation_options import add_excitation_arguments


def test_each_kind_is_made_by_the_designer_under_its_own_name() -> None:
    for kind in KINDS:
        excitation = input_design.design(kind, 2.0, 256, 0.05)
        assert excitation.kind == kind
        assert excitation.codes.shape == (256,)
    with pytest.raises(ValueError, match="unknown excitation 'sine'"):
        input_design.design("sine", 2.0, 256, 0.05)


def test_the_option_offers_exactly_the_kinds() -> None:
    parser = argparse.ArgumentParser()
    add_excitation_arguments(parser)
    (action,) = [a for a in parser._actions if a.dest == "excitation"]
    assert tuple(action.choices) == KINDS
    assert parser.parse_args(["--excitation", "chirp"]).excitation == "chirp"


def test_the_names_load_no_library() -> None:
    code = "import sys, identification.excitation_kinds; print(sorted(sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "'numpy'" not in out.stdout and "'identification.input_design'" not in out.stdout
