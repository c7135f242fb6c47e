"""The claims list against README.md: every claim's text is there verbatim, every number of the README (each of
its sections, CHECKED_SECTIONS) is some claim's value, and a malformed claims file is refused by name."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

from leglab.errors import ConfigError
from validate.claims import spec

README = Path(__file__).resolve().parents[3] / "README.md"
# A number, also one written as a factor or a size ("0.1x", "1600x1000": the x is no part of a word).
NUMBER = re.compile(r"(?:(?<![\w.^])|(?<=\dx))[-+]?(?:\d{1,3}(?:,\d{3})+|\d+)(?:\.\d+)?(?:e[-+]?\d+)?"
                    r"(?!(?!x(?![A-Za-z_]))\w)")
# Numbers that are names, not measurements: equations (Eq. 7-11, equations (1)-(11)), tables, sections, figures,
# rows of the equations, the motors, exponents, the equation phi(te) = 0 that names a root, a signal at t = 0
# (z(0)), exit statuses where a command is said to end with one ("exits 3", "exit 130", "with status 2": their
# values are claimed where "Exit statuses" lists them), SHA-256, an option's value written as the command line
# takes it (`--workers 0`, `--set leg.m=3.0`: examples of the syntax), the sign conditions k <= 0, k < 0 and
# Fn = 0 (a spring that is none, a foot that is off the ground: physics, not a setting) and the unit length
# of a drawing scale ("1 cm = 5 N": its force is claimed).
EXEMPT = re.compile(r"Eqs?\. \d+(-\d+)?|equations \(\d+\)-\(\d+\)|Tables? [IV]+|Sec\. \d+(\.\d+)?|Figs?\. \d+(-\d+)?|row[- ]3"
                    r"|motor [12]\b|\^\d|phi\(te\) = 0|\b[a-z]\(0\)|\bexits?(?: with status)? \d+\b|SHA-256"
                    r"|`--[a-z][\w-]* \d+`|`--set [\w.]+=[^`\s]*`|\bk <=? 0\b|\bFn = 0\b|\b1 cm =")


def _titles(text: str) -> tuple[str, ...]:
    """The README's first line and every "## " heading: each starts a section the test checks."""
    return (text.splitlines()[0],) + tuple(re.findall(r"^## .*$", text, re.MULTILINE))


CHECKED_SECTIONS = _titles(README.read_text())  # all of it: a new section is checked too
# A number the README attributes to a test ("`tests/x.py` asks 1e-12"): covered when that file holds it as written.
CITED = re.compile(r"`(tests/[\w/]+\.py)` (?:asks|checks [\w ]*?to) ([-+]?\d[\d.]*(?:e[-+]?\d+)?)")
# The run-to-run variation the README states for the bench's figures: the relative tol of every bench claim.
VARIATION = re.compile(r"vary by ~(\d+) % between runs")


def section(text: str, title: str) -> str:
    """The README section that starts with ``title`` at a line's start (up to the next ``## ``)."""
    start = 0 if text.startswith(title) else text.index("\n" + title) + 1
    end = text.find("\n## ", start + 1)
    return text[start:end + 1 if end > 0 else len(text)]


def test_the_sections_cover_the_whole_readme() -> None:
    text = README.read_text()
    assert "".join(section(text, t) for t in CHECKED_SECTIONS) == text


def test_every_claim_text_is_in_the_readme_verbatim() -> None:
    readme = README.read_text()
    missing = [c.id for c in spec.load().claims if c.text not in readme]
    assert not missing, f"claims whose text README.md no longer holds: {missing}"


def loose_numbers(text: str, claims: list[spec.Claim]) -> list[tuple[str, str]]:
    """The numbers of one README section no claim covers, each with its context (covered: it is a claim's value,
    found inside that claim's text where the text stands in the section; a number a cited test file holds as
    written; the stated run-to-run variation when it is the stated tolerance of every bench claim that states one;
    EXEMPT's names)."""
    covered: set[int] = set()
    for m in EXEMPT.finditer(text):
        covered.update(range(m.start(), m.end()))
    for m in CITED.finditer(text):
        cited = README.parent / m.group(1)
        if cited.is_file() and m.group(2) in cited.read_text():
            covered.add(m.start(2))
    for m in VARIATION.finditer(text):
        stated = {c.tol for c in claims if c.command == "bench" and c.tol}  # 0 / unstated: an exact count or goal
        if stated == {int(m.group(1)) / 100}:
            covered.add(m.start(1))
    for c in claims:
        at = text.find(c.text)
        while at >= 0:
            for m in NUMBER.finditer(c.text):
                if m.group().lstrip("+-") == c.value.lstrip("+-"):
                    covered.add(at + m.start())
            at = text.find(c.text, at + 1)
    return [(m.group(), text[max(0, m.start() - 30):m.end() + 10].replace("\n", " "))
            for m in NUMBER.finditer(text) if m.start() not in covered and m.start() + (m.group()[0] in "+-") not in covered]


def test_every_number_of_the_checked_sections_is_a_claim() -> None:
    """A number typed into any section of the README without a claim fails here."""
    claims = spec.load().claims
    for title in CHECKED_SECTIONS:
        loose = loose_numbers(section(README.read_text(), title), claims)
        assert not loose, f"{title}: {len(loose)} numbers no claim produces: {loose[:12]}"


def test_a_typed_number_and_a_changed_constant_are_caught() -> None:
    """The check can fail: a duration typed into "Parameters" is loose, and so is a default whose text is edited
    to another value than the claim's (the claim's text no longer stands there)."""
    claims = spec.load().claims
    text = section(README.read_text(), "## Parameters")
    assert not loose_numbers(text, claims)
    assert [n for n, _ in loose_numbers(text + "It takes about 7.5 min.\n", claims)] == ["7.5"]
    assert "(Td 0.14 s," in text
    assert [n for n, _ in loose_numbers(text.replace("(Td 0.14 s,", "(Td 0.15 s,"), claims)] == ["0.15"]


def test_each_value_is_one_number_of_its_text() -> None:
    for c in spec.load().claims:
        found = [m.group() for m in NUMBER.finditer(c.text)]
        assert c.value in found, f"{c.id}: value {c.value!r} is not a number of its text {c.text!r} ({found})"


def test_default_tolerance_is_half_the_last_digit() -> None:
    # by the rounding rule: "0.47" stands for [0.465, 0.475]
    assert spec.half_unit("0.47") == pytest.approx(0.005)
    assert spec.half_unit("1.006e-3") == pytest.approx(5e-7)
    assert spec.half_unit("6,622") == pytest.approx(0.5)
    assert spec.half_unit("32") == pytest.approx(0.5)


def _doc() -> dict:
    return tomllib.loads(spec.SPEC_PATH.read_text())


@pytest.mark.parametrize("drop", ["text", "command", "file", "value", "unit", "id"])
def test_a_claim_without_a_key_is_refused_by_name(drop: str) -> None:
    doc = _doc()
    del doc["claims"][0][drop]
    with pytest.raises(ConfigError, match=f"missing key '{drop}'"):
        spec.parse(doc)


def test_an_unknown_command_is_refused_with_the_allowed_ones() -> None:
    doc = _doc()
    doc["claims"][0]["command"] = "validate_nonesuch"
    with pytest.raises(ConfigError, match=r"command = 'validate_nonesuch': unknown; allowed: .*validate"):
        spec.parse(doc)


@pytest.mark.parametrize("field, value, message", [
    ("value", "about 3", "not a number as written"),
    ("value", "99.99", "is not in its text"),
    ("scale", "furlongs", "scale = 'furlongs'"),
    ("compare", "near", "compare = 'near'"),
    ("file", "nonesuch.json", "is not among"),
    ("colour", "red", "unknown key 'colour'"),
])
def test_a_malformed_claim_is_refused(field: str, value: str, message: str) -> None:
    doc = _doc()
    doc["claims"][0][field] = value
    with pytest.raises(ConfigError, match=re.escape(message)):
        spec.parse(doc)


def test_a_duplicate_id_and_a_bad_speed_are_refused() -> None:
    doc = _doc()
    doc["claims"].append(dict(doc["claims"][0]))
    with pytest.raises(ConfigError, match="given twice"):
        spec.parse(doc)
    doc = _doc()
    doc["commands"]["validate"]["speed"] = "medium"
    with pytest.raises(ConfigError, match="speed = 'medium'; allowed: fast, slow"):
        spec.parse(doc)
