"""Both parsers, the printers and the syntax checker."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planners.stl import (
    INF,
    MAX_DEPTH,
    And,
    EachAgent,
    Enter,
    Equiv,
    F,
    Finally,
    G,
    Globally,
    Implies,
    Interval,
    Not,
    NotEnter,
    Or,
    Prop,
    STLSyntaxError,
    U,
    Until,
    as_formula,
    check_syntax,
    parse,
    parse_preorder,
    substitute,
    to_infix,
    to_preorder,
)
from planners.stl.parser import describe_names, split_preorder
from tests.stl.strategies import formulas

a, b, c = Enter("a"), Enter("b"), Enter("c")


# --- infix ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text, expected",
    [
        # The and the paper's examples.
        (
            "F[0,10] enter(Kitchen) & G !enter(LivingRoom)",
            And(F(Enter("Kitchen"), 0, 10), G(Not(Enter("LivingRoom")))),
        ),
        (
            "G (enter(key1) -> F[0,5] enter(door1))",
            G(Implies(Enter("key1"), F(Enter("door1"), 0, 5))),
        ),
        ("!enter(door1) U enter(key1)", U(Not(Enter("door1")), Enter("key1"))),
        # Every operator, in symbols and in words.
        ("!enter(a)", Not(a)),
        ("not enter(a)", Not(a)),
        ("~enter(a)", Not(a)),
        ("enter(a) & enter(b)", And(a, b)),
        ("enter(a) and enter(b)", And(a, b)),
        ("enter(a) && enter(b)", And(a, b)),
        ("enter(a) | enter(b)", Or(a, b)),
        ("enter(a) or enter(b)", Or(a, b)),
        ("enter(a) -> enter(b)", Implies(a, b)),
        ("enter(a) implies enter(b)", Implies(a, b)),
        ("enter(a) => enter(b)", Implies(a, b)),
        ("enter(a) <-> enter(b)", Equiv(a, b)),
        ("enter(a) iff enter(b)", Equiv(a, b)),
        ("F enter(a)", Finally(a)),
        ("finally enter(a)", Finally(a)),
        ("eventually[1,2] enter(a)", F(a, 1, 2)),
        ("G[0, 5] enter(a)", G(a, 0, 5)),
        ("globally [2:3] enter(a)", G(a, 2, 3)),
        ("always enter(a)", Globally(a)),
        ("enter(a) U[1,4] enter(b)", U(a, b, 1, 4)),
        ("enter(a) until enter(b)", U(a, b)),
        ("F[0,inf] enter(a)", Finally(a)),
        ("F[3,infinite] enter(a)", F(a, 3)),
        ("F[0.5,1e1] enter(a)", F(a, 0.5, 10)),
        ("not_enter(a)", NotEnter("a")),
        ("enter(a, 2)", Enter("a", 2)),
        ("not_enter(a,0)", NotEnter("a", 0)),
        ("each_agent(F enter(goal))", EachAgent(F(Enter("goal")))),
        ("prop_3 & prop_1", And(Prop("prop_3"), Prop("prop_1"))),
        # Precedence and associativity.
        ("enter(a) | enter(b) & enter(c)", Or(a, And(b, c))),
        ("enter(a) & enter(b) & enter(c)", And(And(a, b), c)),
        ("enter(a) -> enter(b) -> enter(c)", Implies(a, Implies(b, c))),
        ("enter(a) U enter(b) U enter(c)", U(a, U(b, c))),
        ("enter(a) & enter(b) U enter(c)", And(a, U(b, c))),
        ("F enter(a) U enter(b)", U(F(a), b)),
        ("!enter(a) & enter(b)", And(Not(a), b)),
        ("!(enter(a) & enter(b))", Not(And(a, b))),
        ("enter(a) <-> enter(b) -> enter(c)", Equiv(a, Implies(b, c))),
        ("((enter(a)))", a),
    ],
)
def test_infix(text, expected):
    assert parse(text) == expected
    assert check_syntax(text) == []


def test_words_are_case_insensitive():
    assert parse("Finally enter(a) AND Globally NOT enter(b)") == And(Finally(a), Globally(Not(b)))


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("", "empty"),
        ("   ", "empty"),
        ("enter(a) &", "expected a formula, found end of text"),
        ("& enter(a)", "needs a formula on its left"),
        ("F[10,5] enter(a)", "interval [10,5] after 'F': start after end"),
        ("F[-1,5] enter(a)", "start must be a finite time >= 0"),
        ("F[0,x] enter(a)", "needs a number as its end"),
        ("F[0] enter(a)", "needs two bounds"),
        ("enter(a) enter(b)", "the formula already ended"),
        ("F", "needs a formula after it"),
        ("(enter(a)", "never closed"),
        ("enter(a))", "unmatched ')'"),
        ("enter(a]", "unmatched ']'"),
        ("enter()", "needs a region name"),
        ("enter(a, x)", "must be an index"),
        ("enter(a, 1.5)", "must be an index"),
        ("Kitchen", "unknown name 'Kitchen'"),
        ("F Kitchen", "write enter(Kitchen) or not_enter(Kitchen)"),
        ("enter(a) $ enter(b)", "unexpected character(s) '$' at character 10"),
        ("each_agent enter(a)", "expected '(' after 'each_agent'"),
    ],
)
def test_infix_problems(text, fragment):
    problems = check_syntax(text)
    assert problems, text
    assert any(fragment in p.message for p in problems), [p.message for p in problems]
    with pytest.raises(STLSyntaxError) as error:
        parse(text)
    assert error.value.problems == problems
    assert fragment in str(error.value)


def test_every_lexical_problem_is_reported():
    problems = check_syntax("(enter(a) $ (enter(b) # F[9,1] enter(c)")
    messages = [p.message for p in problems]
    assert sum("never closed" in m for m in messages) == 2
    assert sum("unexpected character" in m for m in messages) == 2
    assert any("start after end" in m for m in messages)
    positions = [p.position for p in problems]
    assert positions == sorted(positions)


def test_unknown_regions_name_the_known_ones():
    regions = [f"room{i}" for i in range(1, 13)]
    problems = check_syntax("F enter(room13) & G not_enter(room2)", regions)
    assert [p.message for p in problems] == [
        "unknown region 'room13' at character 9; known: room1..room12"
    ]
    assert problems[0].kind == "region"
    hint = check_syntax("F enter(Kitchn)", {"Kitchen": [0, 1, 0, 1], "LivingRoom": [0, 1, 0, 1]})
    assert "did you mean 'Kitchen'?" in hint[0].message
    # Several unknown regions: each is reported.
    assert len(check_syntax("enter(x) & enter(y) & enter(room1)", regions)) == 2


def test_agent_indices_and_propositions_are_checked_in_context():
    assert check_syntax("enter(a, 3)") == []
    [problem] = check_syntax("enter(a, 3)", n_agents=3)
    assert "agent index 3" in problem.message and "0..2" in problem.message
    assert check_syntax("F prop_1") == []
    [problem] = check_syntax("F prop_1", regions=["a"])
    assert "placeholder proposition" in problem.message


def test_describe_names():
    assert describe_names(["room1", "room2", "room3", "Kitchen", "key1", "key2"]) == (
        "key1, key2, room1..room3, Kitchen"
    )
    assert describe_names(["room1", "room3", "room4", "room5", "room9"]) == (
        "room1, room3..room5, room9"
    )
    assert describe_names([]) == "(none)"


# --- pre-order ----------------------------------------------------------------------

PAPER_PREORDER = [
    (
        ["and", "finally", "enter(room1)", "globally [0,5]", "not_enter(room2)"],
        And(Finally(Enter("room1")), G(NotEnter("room2"), 0, 5)),
    ),
    # From the paper's NL2TL prompt examples (lifted propositions).
    (
        ["and", "imply", "prop_1", "prop_2", "imply", "prop_3", "negation", "prop_2"],
        And(
            Implies(Prop("prop_1"), Prop("prop_2")),
            Implies(Prop("prop_3"), Not(Prop("prop_2"))),
        ),
    ),
    (
        ["imply", "prop_1", "finally [300, infinite]", "prop_2"],
        Implies(Prop("prop_1"), F(Prop("prop_2"), 300)),
    ),
    (
        ["imply", "prop_1", "and", "negation", "prop_2", "until", "prop_3", "prop_4"],
        Implies(Prop("prop_1"), And(Not(Prop("prop_2")), Until(Prop("prop_3"), Prop("prop_4")))),
    ),
    (
        ["imply", "finally [0, 500]", "prop_2", "finally [0, 999]", "prop_1"],
        Implies(F(Prop("prop_2"), 0, 500), F(Prop("prop_1"), 0, 999)),
    ),
    (["equal", "enter(a)", "globally [0,infinite]", "enter(b)"], Equiv(a, Globally(b))),
    (["until [2,8]", "not_enter(door1)", "enter(key1)"], U(NotEnter("door1"), Enter("key1"), 2, 8)),
    (["each_agent", "finally", "enter(goal1)"], EachAgent(Finally(Enter("goal1")))),
    (["not", "enter(a, 1)"], Not(Enter("a", 1))),
]


@pytest.mark.parametrize("tokens, expected", PAPER_PREORDER)
def test_preorder(tokens, expected):
    assert parse_preorder(tokens) == expected
    assert parse_preorder(str(tokens)) == expected
    assert check_syntax(tokens) == []


def test_chips_challenge_formula_from_the_papers_results():
    # The syntactically correct STL that the paper's run produced for Chip's Challenge.
    tokens = (
        "['and', 'and', 'finally', 'and', 'enter(room6)', 'enter(room7)', 'globally', 'and', "
        "'and', 'and', 'and', 'and', 'and', 'and', 'and', 'not_enter(room13)', "
        "'not_enter(room14)', 'not_enter(room15)', 'not_enter(room16)', 'not_enter(room17)', "
        "'not_enter(room18)', 'not_enter(room19)', 'not_enter(room20)', 'not_enter(room21)', "
        "'and', 'and', 'and', 'and', 'until', 'not_enter(room8)', 'enter(room1)', 'until', "
        "'not_enter(room9)', 'enter(room2)', 'until', 'not_enter(room10)', 'enter(room3)', "
        "'until', 'not_enter(room11)', 'enter(room4)', 'until', 'not_enter(room12)', "
        "'enter(room5)']"
    )
    regions = [f"room{i}" for i in range(1, 22)]
    f = parse_preorder(tokens, regions)
    assert f.regions() == frozenset(regions)
    assert sum(isinstance(n, Until) for n in f.walk()) == 5
    assert to_preorder(f) == split_preorder(tokens)
    assert check_syntax(tokens, regions[:-1])[0].message.startswith("unknown region 'room21'")


def test_preorder_text_without_quotes():
    assert parse_preorder("and finally enter(a) globally [0,5] not_enter(b)") == And(
        Finally(a), G(NotEnter("b"), 0, 5)
    )
    assert parse_preorder("[until, enter(a, 1), enter(b)]") == Until(Enter("a", 1), b)


@pytest.mark.parametrize(
    "tokens, fragment",
    [
        (["and", "finally", "enter(room1)"], "'and' at token 1 needs 2 operands but has 1"),
        (["and", "enter(a)", "enter(b)", "enter(c)"], "holds 2 separate formulas"),
        (["finally"], "'finally' at token 1 needs 1 operand but has 0"),
        ([], "empty"),
        (["enter(a"], "unknown token 'enter(a'"),
        (["banana"], "unknown token 'banana' at token 1"),
        (["finally [5,1]", "enter(a)"], "start after end"),
        (["finally [5]", "enter(a)"], "needs two bounds"),
        (["and [0,5]", "enter(a)", "enter(b)"], "takes no time interval"),
        (["enter(a, x)"], "must be an index"),
        (["enter(a b)"], "unknown token"),
        ([3, "enter(a)"], "token 1 is int, not a string"),
        ("['and', 'enter(a)', enter(b)]", "every token must be quoted"),
    ],
)
def test_preorder_problems(tokens, fragment):
    problems = check_syntax(tokens, form="preorder")
    assert any(fragment in p.message for p in problems), [p.message for p in problems]
    with pytest.raises(STLSyntaxError):
        parse_preorder(tokens)


def test_preorder_reports_every_problem():
    tokens = ["and", "or", "enter(room9)", "finally [4,2]", "enter(a)", "globally"]
    messages = [p.message for p in check_syntax(tokens, ["a", "room1"])]
    assert any("unknown region 'room9' at token 3" in m for m in messages)
    assert any("start after end" in m for m in messages)
    assert any("'globally' at token 6 needs 1 operand but has 0" in m for m in messages)


def test_auto_detection_of_the_form():
    assert as_formula("['finally', 'enter(a)']") == Finally(a)
    assert as_formula("and enter(a) enter(b)") == And(a, b)
    assert as_formula("enter(a) and enter(b)") == And(a, b)
    assert as_formula(And(a, b)) is not None
    with pytest.raises(STLSyntaxError, match="unknown region 'b'"):
        as_formula(And(a, b), regions=["a"])


# --- round trips ---------------------------------------------------------------------


@settings(max_examples=300, deadline=None)
@given(formulas())
def test_infix_round_trip(f):
    text = to_infix(f)
    assert parse(text) == f
    assert check_syntax(text) == []


@settings(max_examples=300, deadline=None)
@given(formulas())
def test_preorder_round_trip(f):
    tokens = to_preorder(f)
    assert parse_preorder(tokens) == f
    assert parse_preorder(str(tokens)) == f


@settings(max_examples=100, deadline=None)
@given(formulas())
def test_both_forms_agree(f):
    assert parse_preorder(to_preorder(parse(to_infix(f)))) == f


def test_canonical_spelling():
    f = And(F(a, 0, 20), G(Not(b), 0, INF))
    assert to_infix(f) == "F[0,20] enter(a) & G !enter(b)"
    assert to_preorder(f) == [
        "and",
        "finally [0,20]",
        "enter(a)",
        "globally",
        "negation",
        "enter(b)",
    ]
    g = U(a, b, 2.5, INF)
    assert to_infix(g) == "enter(a) U[2.5,inf] enter(b)"
    assert to_preorder(g) == ["until [2.5,infinite]", "enter(a)", "enter(b)"]
    assert to_infix(Or(And(a, b), c)) == "enter(a) & enter(b) | enter(c)"
    assert to_infix(And(a, Or(b, c))) == "enter(a) & (enter(b) | enter(c))"
    assert str(Not(And(a, b))) == "!(enter(a) & enter(b))"


def test_formulas_compare_by_value_and_compose():
    assert parse("enter(a) & enter(b)") == parse("(enter(a)) and (enter(b))")
    assert hash(parse("F enter(a)")) == hash(Finally(Enter("a")))
    assert And(a, b) != Or(a, b)
    assert (a & b) | ~c == Or(And(a, b), Not(c))
    assert (a >> b) == Implies(a, b)
    assert Finally(a) == Finally(a, Interval(0, INF))


def test_interval_validation():
    with pytest.raises(ValueError, match="start after end"):
        Interval(5, 1)
    with pytest.raises(ValueError, match=">= 0"):
        Interval(-1, 1)


def test_substitute_fills_propositions():
    lifted = parse_preorder(["and", "finally", "prop_1", "globally", "prop_2"])
    f = substitute(lifted, {"prop_1": Enter("room1"), "prop_2": NotEnter("room2")})
    assert f == And(Finally(Enter("room1")), Globally(NotEnter("room2")))
    assert f.propositions() == frozenset()
    with pytest.raises(KeyError, match="prop_2"):
        substitute(lifted, {"prop_1": a})


def test_formula_queries():
    f = parse("each_agent(F enter(g1)) & G not_enter(wall, 2) & F prop_1")
    assert f.regions() == {"g1", "wall"}
    assert f.agents() == {2}
    assert f.propositions() == {"prop_1"}
    assert f.depth() == 5


# --- malformed input never escapes as anything but STLSyntaxError ------------------


@settings(max_examples=400, deadline=None)
@given(st.text(max_size=80))
def test_arbitrary_text_never_crashes(text):
    problems = check_syntax(text)
    if problems:
        with pytest.raises(STLSyntaxError):
            as_formula(text)
    else:
        f = as_formula(text)
        assert parse(to_infix(f)) == f


ALPHABET = [*"()[],&|!->< ", "enter(a)", "F", "G", "U", "[0,5]", "and", "not_enter(b)"]


@settings(max_examples=300, deadline=None)
@given(st.lists(st.sampled_from(ALPHABET), max_size=25).map("".join))
def test_near_miss_text_never_crashes(text):
    check_syntax(text)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.one_of(st.text(max_size=12), st.sampled_from(["and", "finally", "enter(a)"]))))
def test_arbitrary_token_lists_never_crash(tokens):
    check_syntax(tokens, form="preorder")


@pytest.mark.parametrize(
    "junk",
    [
        "(" * 10_000 + "enter(a)" + ")" * 10_000,
        "(" * 10_000,
        ")" * 10_000,
        "!" * 10_000 + "enter(a)",
        "enter(a) -> " * 5_000 + "enter(b)",
        " & ".join(["enter(a)"] * 5_000),
        "[" * 5_000 + "]" * 4_000,
        bytes(range(256)).decode("latin-1"),
        "\x00\x01\x02" * 1000,
        "enter(" * 3000,
        "x" * 200_000,
    ],
)
def test_pathological_text(junk):
    problems = check_syntax(junk)
    assert problems
    with pytest.raises(STLSyntaxError):
        as_formula(junk)


def test_pathological_token_lists():
    assert check_syntax(["negation"] * 10_000 + ["enter(a)"])[0].message.startswith(
        f"formula nests deeper than {MAX_DEPTH}"
    )
    assert check_syntax(["and"] * 10_000)
    assert check_syntax("['" + "', '".join(["and"] * 3000) + "']")
    assert check_syntax([None, b"x", 1.5])


def test_non_text_input():
    assert "expected text or a list" in check_syntax(42)[0].message  # type: ignore[arg-type]
    assert parse_preorder(b"['finally', 'enter(a)']") == Finally(a)  # type: ignore[arg-type]
