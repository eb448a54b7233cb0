"""Unit tests of replica.learning.elman: gradient, training rule, learning, state partitioning,
errors."""

import numpy as np
import pytest

from replica.learning.elman import (
    ElmanNetwork,
    gradient,
    partition_cell,
    partition_cells,
    partition_transitions,
    pattern_loss,
)


def _cyclic(n, p_repeat, seed, max_len=30, n_symbols=3):
    """Sequences of the cyclic grammar 0 -> 1 -> 2 -> 0, each symbol repeated w.p. p_repeat."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        length = int(rng.integers(2, max_len))
        s = [int(rng.integers(n_symbols))]
        while len(s) < length:
            s.append(s[-1] if rng.random() < p_repeat else (s[-1] + 1) % n_symbols)
        out.append(s)
    return out


def _sigmoid(a):
    return 1.0 / (1.0 + np.exp(-a))


def _reference_epoch(Wh, Wo, sequences, lr, mom, c0):
    """One epoch of the documented rule in plain numpy: online, momentum, context reset."""
    Wh, Wo = Wh.copy(), Wo.copy()
    vWh, vWo = np.zeros_like(Wh), np.zeros_like(Wo)
    n_sym, n_hidden = Wo.shape[0], Wo.shape[1] - 1
    for seq in sequences:
        c = np.full(n_hidden, c0)
        for s, nxt in zip(seq[:-1], seq[1:]):
            x = np.concatenate([np.eye(n_sym)[s], c, [1.0]])
            h = _sigmoid(Wh @ x)
            hb = np.append(h, 1.0)
            y = _sigmoid(Wo @ hb)
            d_out = (y - np.eye(n_sym)[nxt]) * y * (1 - y)
            d_hid = (Wo[:, :n_hidden].T @ d_out) * h * (1 - h)
            vWo = mom * vWo - lr * np.outer(d_out, hb)
            vWh = mom * vWh - lr * np.outer(d_hid, x)
            Wo += vWo
            Wh += vWh
            c = h
    return Wh, Wo


# ---------------------------------------------------------------- gradient and training rule
def test_gradient_matches_finite_differences():
    rng = np.random.default_rng(3)
    n_sym, n_hidden = 4, 3
    Wh = rng.normal(scale=0.8, size=(n_hidden, n_sym + n_hidden + 1))
    Wo = rng.normal(scale=0.8, size=(n_sym, n_hidden + 1))
    context = rng.random(n_hidden)
    for symbol, target in [(0, 1), (2, 2), (3, 0)]:
        loss, gWh, gWo = gradient(Wh, Wo, symbol, target, context)
        assert loss == pytest.approx(pattern_loss(Wh, Wo, symbol, target, context))
        eps = 1e-6
        for W, g, which in ((Wh, gWh, 0), (Wo, gWo, 1)):
            num = np.zeros_like(W)
            for idx in np.ndindex(W.shape):
                Wp, Wm = W.copy(), W.copy()
                Wp[idx] += eps
                Wm[idx] -= eps
                args_p = (Wp, Wo) if which == 0 else (Wh, Wp)
                args_m = (Wm, Wo) if which == 0 else (Wh, Wm)
                num[idx] = (pattern_loss(*args_p, symbol, target, context)
                            - pattern_loss(*args_m, symbol, target, context)) / (2 * eps)
            rel = np.linalg.norm(g - num) / max(np.linalg.norm(g) + np.linalg.norm(num), 1e-12)
            assert rel < 1e-5
        # only the column of the input symbol gets an input-weight gradient
        others = [c for c in range(n_sym) if c != symbol]
        assert np.all(gWh[:, others] == 0.0)


def test_one_epoch_follows_online_momentum_rule():
    seqs = [[0, 1, 2, 0, 1], [2, 2, 0], [1, 0]]
    net = ElmanNetwork(3, n_hidden=2, n_epochs=1, learning_rate=0.3, momentum=0.7,
                       initial_context=0.5, shuffle=False, random_state=5)
    start = ElmanNetwork(3, n_hidden=2, random_state=5).init_weights()
    net.fit(seqs)
    Wh, Wo = _reference_epoch(start.hidden_weights_, start.output_weights_, seqs, 0.3, 0.7, 0.5)
    np.testing.assert_allclose(net.hidden_weights_, Wh, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(net.output_weights_, Wo, rtol=1e-12, atol=1e-14)


def test_mse_conventions_and_history():
    seqs = _cyclic(20, 0.3, seed=1)
    net = ElmanNetwork(3, n_epochs=5, random_state=0).fit(seqs, validation=seqs[:10])
    h = net.history_
    assert list(h["epoch"]) == list(range(6))
    assert h["train_mse"][-1] == pytest.approx(net.mse(seqs))
    assert h["validation_mse"][-1] == pytest.approx(net.mse(seqs[:10]))
    assert net.mse(seqs, per_output=True) == pytest.approx(net.mse(seqs) / 3)
    np.testing.assert_allclose(h["train_mse_per_output"], h["train_mse"] / 3)
    # by hand: sum of squared output errors per pattern, averaged over all patterns
    errs = []
    for s in seqs:
        y = net.predict_next(s)[:-1]
        errs.extend(((y - np.eye(3)[s[1:]]) ** 2).sum(axis=1))
    assert net.mse(seqs) == pytest.approx(np.mean(errs))
    assert "validation_mse" not in ElmanNetwork(3, n_epochs=1, random_state=0).fit(seqs).history_


def test_determinism():
    seqs = _cyclic(30, 0.3, seed=2)
    a = ElmanNetwork(3, n_epochs=20, random_state=7).fit(seqs, seqs[:5])
    b = ElmanNetwork(3, n_epochs=20, random_state=7).fit(seqs, seqs[:5])
    c = ElmanNetwork(3, n_epochs=20, random_state=8).fit(seqs, seqs[:5])
    np.testing.assert_array_equal(a.hidden_weights_, b.hidden_weights_)
    np.testing.assert_array_equal(a.output_weights_, b.output_weights_)
    for k in a.history_:
        np.testing.assert_array_equal(a.history_[k], b.history_[k])
    assert not np.array_equal(a.hidden_weights_, c.hidden_weights_)
    # refitting the same estimator starts again from the seed
    np.testing.assert_array_equal(a.fit(seqs, seqs[:5]).hidden_weights_, b.hidden_weights_)


# ---------------------------------------------------------------- learning
def test_learns_deterministic_cycle_with_two_hidden_units():
    train, val = _cyclic(100, 0.0, seed=3), _cyclic(100, 0.0, seed=4)
    net = ElmanNetwork(3, n_hidden=2, random_state=0).fit(train, val)
    assert net.history_["validation_mse"][-1] < 0.01
    assert net.score(val) == 1.0
    y = net.predict_next([0, 1, 2])
    np.testing.assert_array_equal(y.argmax(axis=1), [1, 2, 0])


def test_learning_reduces_error_on_noisy_grammar():
    train, val = _cyclic(100, 0.3, seed=5), _cyclic(100, 0.3, seed=6)
    untrained = ElmanNetwork(3, n_epochs=0, random_state=1).fit(train)
    net = ElmanNetwork(3, random_state=1).fit(train, val)
    # best possible: 1 - (0.7^2 + 0.3^2) = 0.42 per pattern
    assert net.mse(val) < 0.46
    assert net.mse(val) < untrained.mse(val) - 0.2
    assert net.history_["train_mse"][-1] < net.history_["train_mse"][0]
    assert net.score(val) > 0.65


def test_hidden_states_shape_range_and_context():
    net = ElmanNetwork(4, n_hidden=3, random_state=0).init_weights()
    seq = [0, 3, 1, 1, 2]
    H = net.hidden_states(seq)
    Y = net.predict_next(np.array(seq, dtype=np.int32))
    assert H.shape == (5, 3) and Y.shape == (5, 4)
    assert np.all((H > 0) & (H < 1)) and np.all((Y > 0) & (Y < 1))
    # the first state is read from the initial context; later ones from the previous state
    Wh = net.hidden_weights_
    np.testing.assert_allclose(H[0], _sigmoid(Wh[:, 0] + Wh[:, 4:7] @ net.initial_state()
                                              + Wh[:, 7]))
    np.testing.assert_allclose(H[1], _sigmoid(Wh[:, 3] + Wh[:, 4:7] @ H[0] + Wh[:, 7]))
    np.testing.assert_allclose(net.hidden_states(seq[:2]), H[:2])


# ---------------------------------------------------------------- state partitioning
def test_partition_cells_edges():
    assert partition_cell([0.0, 1.0], 6) == (0, 5)
    assert partition_cell([0.5, 0.999999], 6) == (3, 5)
    assert partition_cell([1 / 6 - 1e-12, 1 / 6], 6) == (0, 1)
    np.testing.assert_array_equal(partition_cells([[0.2, 0.9]], 1), [[0, 0]])
    with pytest.raises(ValueError, match="within"):
        partition_cell([1.2, 0.5], 4)
    with pytest.raises(ValueError, match="n_intervals"):
        partition_cell([0.2, 0.5], 0)


def test_partition_transitions_on_trained_network():
    train = _cyclic(100, 0.3, seed=7)
    net = ElmanNetwork(3, random_state=2).fit(train)
    test = _cyclic(100, 0.3, seed=8, max_len=100)
    q = 6
    initial, triples = partition_transitions(net, test, q)
    assert initial == (3, 3)  # initial context 0.5 on both units
    cells = {c for a, _, b in triples for c in (a, b)}
    assert len(cells) <= q ** net.n_hidden
    for a, s, b in triples:
        assert s in (0, 1, 2)
        for c in (a, b):
            assert isinstance(c, tuple) and len(c) == 2
            assert all(isinstance(i, int) and 0 <= i < q for i in c)
    # every first symbol of a test sequence leaves the initial cell
    assert {s for a, s, _ in triples if a == initial} >= {seq[0] for seq in test}
    # the transitions are exactly those read off hidden_states
    seq = test[0]
    path = [initial] + [tuple(r) for r in partition_cells(net.hidden_states(seq), q).tolist()]
    assert all((path[t], seq[t], path[t + 1]) in triples for t in range(len(seq)))
    # one interval: one cell
    initial1, triples1 = partition_transitions(net, test, 1)
    assert initial1 == (0, 0)
    assert {c for a, _, b in triples1 for c in (a, b)} == {(0, 0)}
    assert {s for _, s, _ in triples1} == {0, 1, 2}


def test_partition_transitions_rejects_bad_input():
    net = ElmanNetwork(3, random_state=0)
    with pytest.raises(RuntimeError, match="no weights"):
        partition_transitions(net, [[0, 1]], 4)
    net.init_weights()
    with pytest.raises(TypeError, match="ElmanNetwork"):
        partition_transitions("net", [[0, 1]], 4)
    with pytest.raises(ValueError, match="n_intervals"):
        partition_transitions(net, [[0, 1]], 2.5)
    with pytest.raises(ValueError, match="unknown symbol"):
        partition_transitions(net, [[0, 3]], 4)


# ---------------------------------------------------------------- errors
def test_bad_sequences_are_rejected():
    net = ElmanNetwork(3, n_epochs=1, random_state=0)
    with pytest.raises(ValueError, match=r"unknown symbol 3 at position 2"):
        net.fit([[0, 1, 3]])
    with pytest.raises(ValueError, match="unknown symbol -1"):
        net.fit([[0, 1], [-1, 0]])
    with pytest.raises(ValueError, match=r"sequences\[1\] is empty"):
        net.fit([[0, 1], []])
    with pytest.raises(ValueError, match="sequences is empty"):
        net.fit([])
    with pytest.raises(ValueError, match="no training pattern"):
        net.fit([[0], [1]])
    with pytest.raises(TypeError, match="flat sequence"):
        net.fit([0, 1, 2])
    with pytest.raises(TypeError, match="single 1-D array"):
        net.fit(np.array([0, 1, 2]))
    with pytest.raises(TypeError, match="integer symbol"):
        net.fit([[0.0, 1.0]])
    with pytest.raises(TypeError, match="integer symbol"):
        net.fit([[True, False]])
    with pytest.raises(TypeError, match="string"):
        net.fit(["abc"])
    with pytest.raises(TypeError, match="list of sequences"):
        net.fit(5)
    with pytest.raises(ValueError, match=r"validation\[0\]"):
        net.fit([[0, 1]], validation=[[5]])
    net.fit(np.array([[0, 1, 2], [2, 0, 1]]))  # a 2-D int array is a set of sequences
    with pytest.raises(ValueError, match="empty"):
        net.hidden_states([])
    with pytest.raises(TypeError, match="1-D"):
        net.hidden_states([[0, 1]])
    with pytest.raises(ValueError, match="no pattern"):
        net.mse([[0]])


def test_bad_hyperparameters_and_weights_are_rejected():
    for kwargs, match in [({"n_symbols": 0}, "n_symbols"), ({"n_hidden": 1.5}, "n_hidden"),
                          ({"learning_rate": 0.0}, "learning_rate"),
                          ({"momentum": 1.0}, "momentum"), ({"n_epochs": -1}, "n_epochs"),
                          ({"initial_context": 1.5}, "initial_context"),
                          ({"init_scale": -1.0}, "init_scale"), ({"shuffle": "yes"}, "shuffle")]:
        args = {"n_symbols": 3, **kwargs}
        with pytest.raises(ValueError, match=match):
            ElmanNetwork(**args).fit([[0, 1]])
    with pytest.raises(TypeError, match="random_state"):
        ElmanNetwork(3, random_state="seed").fit([[0, 1]])
    with pytest.raises(RuntimeError, match="no weights"):
        ElmanNetwork(3).mse([[0, 1]])
    with pytest.raises(ValueError, match="hidden_weights must have shape"):
        ElmanNetwork(3, n_hidden=2).set_weights(np.zeros((2, 5)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="context must have shape"):
        gradient(np.zeros((2, 6)), np.zeros((3, 3)), 0, 1, [0.5])
    with pytest.raises(ValueError, match="unknown symbol"):
        gradient(np.zeros((2, 6)), np.zeros((3, 3)), 0, 3, [0.5, 0.5])


def test_params_and_set_weights_roundtrip():
    net = ElmanNetwork(4, n_hidden=2, random_state=0)
    assert net.get_params()["learning_rate"] == 0.04
    assert net.get_params()["momentum"] == 0.7 and net.get_params()["n_epochs"] == 150
    assert "ElmanNetwork(n_symbols=4" in repr(net)
    src = ElmanNetwork(4, n_hidden=2, random_state=1).init_weights()
    net.set_weights(src.hidden_weights_, src.output_weights_)
    np.testing.assert_array_equal(net.hidden_states([0, 1, 2]), src.hidden_states([0, 1, 2]))
