from playcall.ltl.ast import TRUE, And, Next, Not, Var, atoms, conj, disj, neg


def test_conj_flattens_and_drops_true() -> None:
    a, b, c = Var("a"), Var("b"), Var("c")
    assert conj([a, conj([b, c]), TRUE]) == And((a, b, c))
    assert conj([]) == TRUE
    assert disj([a]) == a


def test_neg_removes_double_negation() -> None:
    assert neg(Not(Var("a"))) == Var("a")


def test_atoms_tracks_next() -> None:
    f = conj([Var("a"), Next(Var("b"))])
    assert atoms(f) == {("a", False), ("b", True)}
