"""Elman's simple recurrent network and dynamic state partitioning (thesis Sect. 3.3, 3.5).

The network (Elman 1990; thesis Fig. 3.4) reads one symbol per step. Its input layer holds the
``n_symbols`` one-hot *true inputs* and ``n_hidden`` *context units*, a copy of the hidden
activations of the previous step (fixed copy connections). With the symbol ``s_t`` and the
context ``c_t = h_{t-1}`` (``c_0 = initial_context``)::

    h_t = sigma(W_x[:, s_t] + W_c c_t + b_h)          hidden layer, logistic sigma
    y_t = sigma(W_o h_t + b_o)                        output layer, logistic sigma

and ``y_t`` is trained to predict the next symbol: the target of pattern ``t`` is the one-hot
code ``d_t`` of ``s_{t+1}``. A sequence of ``L`` symbols gives ``L - 1`` patterns.

Training is Elman's: plain backpropagation of the one-step squared error
``E_t = 1/2 sum_k (y_tk - d_tk)^2`` with the context taken as a fixed input (the gradient is not
carried back through the copy connections, i.e. truncated after one step), with momentum,
updating every weight after every pattern (online)::

    Delta w(t) = -learning_rate dE_t/dw + momentum Delta w(t-1)

The context is reset to ``initial_context`` at the start of every sequence; the momentum term
runs on across patterns, sequences and epochs. Sequences are presented in a fresh random order
every epoch (``shuffle=True``).

MSE convention. :meth:`ElmanNetwork.mse` is the *sum* over the output units of the squared
error of one pattern, averaged over all patterns of all sequences,
``MSE = 1/P sum_t sum_k (y_tk - d_tk)^2``; ``per_output=True`` divides it by ``n_symbols``
(the mean over patterns and output units). The first convention is the one the thesis's final
values (0.54 / 0.59 for the 6-2-6 network, 0.46 / 0.47 for the 4-2-4 network, Sect. 3.5) fit:
for a random walk the best possible prediction is the distribution ``p`` of the next symbol,
whose expected error is ``1 - sum_k p_k^2``, about 0.5 when two or three symbols can follow;
per output unit the same network would score below 0.15.

Dynamic state partitioning (Giles et al. 1992): :func:`partition_transitions` divides the
``[0, 1]`` range of every hidden unit into ``q`` equal intervals, so the hidden layer falls into
at most ``q^n_hidden`` cells, and records the transitions ``(cell, symbol, next cell)`` seen
while the network reads sequences; :mod:`replica.learning.automata` turns them into an automaton.

Example
-------
>>> from replica.learning.elman import ElmanNetwork, partition_transitions
>>> cycle = [[(i + k) % 3 for i in range(20)] for k in range(30)]
>>> net = ElmanNetwork(3, n_hidden=2, n_epochs=150, random_state=0).fit(cycle)
>>> net.mse(cycle) < 0.1
True
>>> start, triples = partition_transitions(net, cycle, n_intervals=6)
>>> start
(3, 3)
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from numbers import Integral, Real

import numpy as np
from numba import njit
from sklearn.base import BaseEstimator

from replica._validation import check_random_state

__all__ = ["ElmanNetwork", "gradient", "pattern_loss", "partition_cell", "partition_cells",
           "partition_transitions"]


# ---------------------------------------------------------------------- compiled kernels
# Weights: ``Wh`` (n_hidden, n_symbols + n_hidden + 1), columns [one-hot input | context | bias];
# ``Wo`` (n_symbols, n_hidden + 1), columns [hidden | bias].

@njit(cache=True, nogil=True)
def _sigmoid(a):
    return 1.0 / (1.0 + np.exp(-a))


@njit(cache=True, nogil=True)
def _forward(Wh, Wo, s, context, h, y):
    """Hidden activations ``h`` and outputs ``y`` for symbol ``s`` and ``context``, in place."""
    n_hidden = Wh.shape[0]
    n_sym = Wo.shape[0]
    for j in range(n_hidden):
        a = Wh[j, s] + Wh[j, n_sym + n_hidden]
        for i in range(n_hidden):
            a += Wh[j, n_sym + i] * context[i]
        h[j] = _sigmoid(a)
    for k in range(n_sym):
        a = Wo[k, n_hidden]
        for j in range(n_hidden):
            a += Wo[k, j] * h[j]
        y[k] = _sigmoid(a)


@njit(cache=True, nogil=True)
def _backward(Wh, Wo, s, target, context, h, y, gWh, gWo, dh):
    """Gradient of ``E = 1/2 sum_k (y_k - d_k)^2`` into ``gWh``, ``gWo``; returns ``2 E``.

    The context is a fixed input (one-step truncated backpropagation).
    """
    n_hidden = Wh.shape[0]
    n_sym = Wo.shape[0]
    sse = 0.0
    for j in range(n_hidden):
        dh[j] = 0.0
    for k in range(n_sym):
        e = y[k] - (1.0 if k == target else 0.0)
        sse += e * e
        delta = e * y[k] * (1.0 - y[k])
        for j in range(n_hidden):
            gWo[k, j] = delta * h[j]
            dh[j] += delta * Wo[k, j]
        gWo[k, n_hidden] = delta
    for j in range(n_hidden):
        delta = dh[j] * h[j] * (1.0 - h[j])
        for c in range(n_sym):
            gWh[j, c] = 0.0
        gWh[j, s] = delta
        for i in range(n_hidden):
            gWh[j, n_sym + i] = delta * context[i]
        gWh[j, n_sym + n_hidden] = delta
    return sse


@njit(cache=True, nogil=True)
def _train_epoch(Wh, Wo, vWh, vWo, symbols, offsets, order, learning_rate, momentum, c0):
    """One epoch of online backpropagation with momentum over the sequences in ``order``."""
    n_hidden = Wh.shape[0]
    n_sym = Wo.shape[0]
    context = np.empty(n_hidden)
    h = np.empty(n_hidden)
    y = np.empty(n_sym)
    dh = np.empty(n_hidden)
    gWh = np.empty_like(Wh)
    gWo = np.empty_like(Wo)
    for q in order:
        for i in range(n_hidden):
            context[i] = c0
        for t in range(offsets[q], offsets[q + 1] - 1):
            s = symbols[t]
            _forward(Wh, Wo, s, context, h, y)
            _backward(Wh, Wo, s, symbols[t + 1], context, h, y, gWh, gWo, dh)
            for j in range(Wh.shape[0]):
                for c in range(Wh.shape[1]):
                    vWh[j, c] = momentum * vWh[j, c] - learning_rate * gWh[j, c]
                    Wh[j, c] += vWh[j, c]
            for k in range(Wo.shape[0]):
                for c in range(Wo.shape[1]):
                    vWo[k, c] = momentum * vWo[k, c] - learning_rate * gWo[k, c]
                    Wo[k, c] += vWo[k, c]
            for i in range(n_hidden):
                context[i] = h[i]


@njit(cache=True, nogil=True)
def _evaluate(Wh, Wo, symbols, offsets, c0):
    """``(sum of squared errors, number of patterns, correct argmax predictions)``."""
    n_hidden = Wh.shape[0]
    n_sym = Wo.shape[0]
    context = np.empty(n_hidden)
    h = np.empty(n_hidden)
    y = np.empty(n_sym)
    sse = 0.0
    n = 0
    correct = 0
    for q in range(offsets.shape[0] - 1):
        for i in range(n_hidden):
            context[i] = c0
        for t in range(offsets[q], offsets[q + 1] - 1):
            _forward(Wh, Wo, symbols[t], context, h, y)
            target = symbols[t + 1]
            best = 0
            for k in range(n_sym):
                e = y[k] - (1.0 if k == target else 0.0)
                sse += e * e
                if y[k] > y[best]:
                    best = k
            n += 1
            if best == target:
                correct += 1
            for i in range(n_hidden):
                context[i] = h[i]
    return sse, n, correct


@njit(cache=True, nogil=True)
def _run(Wh, Wo, seq, c0, H, Y):
    """Hidden activations ``H[t]`` and outputs ``Y[t]`` after reading each symbol of ``seq``."""
    n_hidden = Wh.shape[0]
    context = np.empty(n_hidden)
    for i in range(n_hidden):
        context[i] = c0
    for t in range(seq.shape[0]):
        _forward(Wh, Wo, seq[t], context, H[t], Y[t])
        for i in range(n_hidden):
            context[i] = H[t, i]


# ---------------------------------------------------------------------- input checks
def _check_int(value, name, minimum):
    if not isinstance(value, Integral) or isinstance(value, bool) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _check_real(value, name, lo, hi, lo_open=False, hi_open=False):
    ok = isinstance(value, Real) and not isinstance(value, bool) and np.isfinite(value)
    if ok:
        v = float(value)
        ok = (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if not ok:
        lb, rb = "(" if lo_open else "[", ")" if hi_open else "]"
        raise ValueError(f"{name} must be a number in {lb}{lo}, {hi}{rb}, got {value!r}")
    return float(value)


def _check_sequence(seq, n_symbols: int, name: str = "sequence") -> np.ndarray:
    """One sequence as a 1-D int64 array of symbols in ``0..n_symbols-1``."""
    if isinstance(seq, (str, bytes)):
        raise TypeError(f"{name} must be a sequence of integer symbol indices, got a string "
                        f"{seq!r}; map the symbols to 0..{n_symbols - 1} first")
    try:
        arr = np.asarray(seq)
    except ValueError as exc:
        raise TypeError(f"{name} must be a flat sequence of integer symbols: {exc}") from None
    if arr.ndim != 1:
        raise TypeError(
            f"{name} must be a 1-D sequence of integer symbols, got shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name} is empty: every sequence needs at least one symbol")
    if arr.dtype == object:
        if not all(isinstance(v, Integral) and not isinstance(v, bool) for v in arr):
            bad = next(v for v in arr if not isinstance(v, Integral) or isinstance(v, bool))
            raise TypeError(f"{name} must hold integer symbol indices, got {bad!r} "
                            f"({type(bad).__name__})")
        arr = arr.astype(np.int64)
    elif arr.dtype == bool or not np.issubdtype(arr.dtype, np.integer):
        raise TypeError(f"{name} must hold integer symbol indices, got dtype {arr.dtype}")
    bad = np.flatnonzero((arr < 0) | (arr >= n_symbols))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"{name} holds unknown symbol {int(arr[i])} at position {i}; the "
                         f"symbols are 0..{n_symbols - 1}")
    return np.ascontiguousarray(arr, dtype=np.int64)


def _check_sequences(sequences, n_symbols: int, name: str = "sequences"):
    """A non-empty collection of sequences as ``(list of int64 arrays, symbols, offsets)``."""
    if isinstance(sequences, (str, bytes, Mapping)) or not isinstance(sequences, Iterable):
        raise TypeError(f"{name} must be a list of sequences of integer symbols, got "
                        f"{type(sequences).__name__}")
    if isinstance(sequences, np.ndarray) and sequences.ndim == 1 and sequences.dtype != object:
        raise TypeError(f"{name} must be a collection of sequences, got a single 1-D array; "
                        f"pass [sequence] for one sequence")
    seqs = list(sequences)
    if not seqs:
        raise ValueError(f"{name} is empty: give at least one sequence")
    if isinstance(seqs[0], (Integral, np.integer)):
        raise TypeError(f"{name} must be a collection of sequences, got a flat sequence of "
                        f"symbols; pass [sequence] for one sequence")
    arrays = [_check_sequence(s, n_symbols, f"{name}[{i}]") for i, s in enumerate(seqs)]
    offsets = np.zeros(len(arrays) + 1, dtype=np.int64)
    offsets[1:] = np.cumsum([len(a) for a in arrays])
    return arrays, np.concatenate(arrays), offsets


# ---------------------------------------------------------------------- the network
class ElmanNetwork(BaseEstimator):
    """Elman's (1990) simple recurrent network, trained to predict the next symbol.

    Parameters
    ----------
    n_symbols : int
        Number of symbols: one-hot input units and output units (6 and 4 in Sect. 3.5).
    n_hidden : int
        Hidden (and context) units; the thesis uses 2.
    learning_rate, momentum : float
        Backpropagation step and momentum factor (0.04 and 0.7 in the thesis).
    n_epochs : int
        Passes over the training set (150 in the thesis); 0 leaves the initial weights.
    initial_context : float in [0, 1]
        Activation of every context unit at the start of a sequence. Elman (1990) starts the
        context at 0.5, the middle of the logistic range; so does this default.
    init_scale : float
        Initial weights and biases are drawn uniformly from ``[-init_scale, init_scale]``.
    shuffle : bool
        Present the training sequences in a new random order every epoch (else as given).
    random_state : int, numpy.random.Generator or None
        Seed of the initial weights and of the presentation order.

    Attributes
    ----------
    hidden_weights_ : ndarray, shape (n_hidden, n_symbols + n_hidden + 1)
        Weights into the hidden layer; columns: one-hot inputs, context units, bias.
    output_weights_ : ndarray, shape (n_symbols, n_hidden + 1)
        Weights into the output layer; columns: hidden units, bias.
    history_ : dict of ndarray
        After every epoch (entry 0: the initial weights): ``"epoch"``, ``"train_mse"`` and
        ``"train_mse_per_output"``, and with validation sequences ``"validation_mse"`` and
        ``"validation_mse_per_output"`` (conventions of :meth:`mse`).
    """

    def __init__(
        self,
        n_symbols: int,
        n_hidden: int = 2,
        learning_rate: float = 0.04,
        momentum: float = 0.7,
        n_epochs: int = 150,
        initial_context: float = 0.5,
        init_scale: float = 0.5,
        *,
        shuffle: bool = True,
        random_state=None,
    ):
        self.n_symbols = n_symbols
        self.n_hidden = n_hidden
        self.learning_rate = learning_rate
        self.momentum = momentum
        self.n_epochs = n_epochs
        self.initial_context = initial_context
        self.init_scale = init_scale
        self.shuffle = shuffle
        self.random_state = random_state

    # ------------------------------------------------------------------ set-up
    def _validate(self):
        _check_int(self.n_symbols, "n_symbols", 1)
        _check_int(self.n_hidden, "n_hidden", 1)
        _check_int(self.n_epochs, "n_epochs", 0)
        _check_real(self.learning_rate, "learning_rate", 0.0, np.inf, lo_open=True,
                    hi_open=True)
        _check_real(self.momentum, "momentum", 0.0, 1.0, hi_open=True)
        _check_real(self.initial_context, "initial_context", 0.0, 1.0)
        _check_real(self.init_scale, "init_scale", 0.0, np.inf, hi_open=True)
        if not isinstance(self.shuffle, (bool, np.bool_)):
            raise ValueError(f"shuffle must be True or False, got {self.shuffle!r}")

    def init_weights(self, rng=None) -> ElmanNetwork:
        """Draw every weight and bias uniformly from ``[-init_scale, init_scale]``."""
        self._validate()
        rng = check_random_state(self.random_state if rng is None else rng)
        n, m = self.n_hidden, self.n_symbols
        a = float(self.init_scale)
        self.hidden_weights_ = rng.uniform(-a, a, size=(n, m + n + 1))
        self.output_weights_ = rng.uniform(-a, a, size=(m, n + 1))
        return self

    def set_weights(self, hidden_weights, output_weights) -> ElmanNetwork:
        """Use the given weight matrices (shapes as in the attributes); returns ``self``."""
        self._validate()
        n, m = self.n_hidden, self.n_symbols
        Wh = _check_matrix(hidden_weights, (n, m + n + 1), "hidden_weights")
        Wo = _check_matrix(output_weights, (m, n + 1), "output_weights")
        self.hidden_weights_, self.output_weights_ = Wh.copy(), Wo.copy()
        return self

    def initial_state(self) -> np.ndarray:
        """The context before the first symbol: ``n_hidden`` copies of ``initial_context``."""
        self._validate()
        return np.full(self.n_hidden, float(self.initial_context))

    def _check_fitted(self):
        if getattr(self, "hidden_weights_", None) is None:
            raise RuntimeError("this ElmanNetwork has no weights yet: call fit(), "
                               "init_weights() or set_weights() first")

    # ------------------------------------------------------------------ training
    def fit(self, sequences, validation=None) -> ElmanNetwork:
        """Initialise the weights at random and train for ``n_epochs`` epochs.

        ``sequences`` (and ``validation``) are collections of sequences of integer symbols in
        ``0..n_symbols-1``. Returns ``self``; the error after every epoch is in ``history_``.
        """
        self._validate()
        _, sym, off = _check_sequences(sequences, self.n_symbols, "sequences")
        if len(sym) == len(off) - 1:
            raise ValueError("sequences give no training pattern: every sequence has one "
                             "symbol, and a pattern needs a symbol and its successor")
        val = None
        if validation is not None:
            _, vsym, voff = _check_sequences(validation, self.n_symbols, "validation")
            if len(vsym) == len(voff) - 1:
                raise ValueError("validation gives no pattern: every sequence has one symbol")
            val = (vsym, voff)
        rng = check_random_state(self.random_state)
        self.init_weights(rng)
        Wh, Wo = self.hidden_weights_, self.output_weights_
        vWh, vWo = np.zeros_like(Wh), np.zeros_like(Wo)
        n_seq = len(off) - 1
        c0 = float(self.initial_context)
        lr, mom = float(self.learning_rate), float(self.momentum)
        n_epochs = int(self.n_epochs)
        train_mse = np.empty(n_epochs + 1)
        val_mse = np.empty(n_epochs + 1)
        for epoch in range(n_epochs + 1):
            if epoch > 0:
                order = rng.permutation(n_seq) if self.shuffle else np.arange(n_seq)
                _train_epoch(Wh, Wo, vWh, vWo, sym, off, order.astype(np.int64), lr, mom, c0)
            sse, n, _ = _evaluate(Wh, Wo, sym, off, c0)
            train_mse[epoch] = sse / n
            if val is not None:
                sse, n, _ = _evaluate(Wh, Wo, val[0], val[1], c0)
                val_mse[epoch] = sse / n
        if not (np.all(np.isfinite(Wh)) and np.all(np.isfinite(Wo))):
            raise FloatingPointError("Elman training produced non-finite weights; lower "
                                     "learning_rate or momentum")
        m = self.n_symbols
        self.history_ = {"epoch": np.arange(n_epochs + 1), "train_mse": train_mse,
                         "train_mse_per_output": train_mse / m}
        if val is not None:
            self.history_["validation_mse"] = val_mse
            self.history_["validation_mse_per_output"] = val_mse / m
        return self

    # ------------------------------------------------------------------ reading
    def _run(self, sequence):
        self._check_fitted()
        seq = _check_sequence(sequence, self.n_symbols)
        H = np.empty((len(seq), self.n_hidden))
        Y = np.empty((len(seq), self.n_symbols))
        _run(self.hidden_weights_, self.output_weights_, seq, float(self.initial_context), H, Y)
        return H, Y

    def hidden_states(self, sequence) -> np.ndarray:
        """Hidden activations after reading each symbol, shape ``(len(sequence), n_hidden)``.

        Row ``t`` is ``h_t``, the state the network is in once it has read ``s_t``; the state
        before the first symbol is :meth:`initial_state`.
        """
        return self._run(sequence)[0]

    def predict_next(self, sequence) -> np.ndarray:
        """Output activations after each symbol, shape ``(len(sequence), n_symbols)``.

        Row ``t`` is the network's prediction of symbol ``t + 1`` (one logistic unit per
        symbol; the rows need not sum to one).
        """
        return self._run(sequence)[1]

    def _errors(self, sequences):
        self._check_fitted()
        _, sym, off = _check_sequences(sequences, self.n_symbols)
        sse, n, correct = _evaluate(self.hidden_weights_, self.output_weights_, sym, off,
                                    float(self.initial_context))
        if n == 0:
            raise ValueError("sequences give no pattern: every sequence has one symbol, and "
                             "a pattern needs a symbol and its successor")
        return sse, n, correct

    def mse(self, sequences, per_output: bool = False) -> float:
        """Mean squared error of the next-symbol prediction over all patterns of ``sequences``.

        ``1/P sum_t sum_k (y_tk - d_tk)^2``: the squared errors of the ``n_symbols`` outputs
        summed for each pattern (a symbol and its successor), averaged over the ``P`` patterns
        of all sequences. With ``per_output=True`` it is also averaged over the output units
        (divided by ``n_symbols``).
        """
        sse, n, _ = self._errors(sequences)
        return float(sse / n / (self.n_symbols if per_output else 1))

    def score(self, sequences, y=None) -> float:
        """Share of patterns whose most active output is the true next symbol."""
        _, n, correct = self._errors(sequences)
        return float(correct / n)


def _check_matrix(W, shape, name):
    try:
        arr = np.asarray(W, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric: {exc}") from None
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return np.ascontiguousarray(arr)


# ---------------------------------------------------------------------- one-step gradient
def _pattern_args(hidden_weights, output_weights, symbol, target, context):
    Wh = np.ascontiguousarray(np.asarray(hidden_weights, dtype=float))
    Wo = np.ascontiguousarray(np.asarray(output_weights, dtype=float))
    if Wh.ndim != 2 or Wo.ndim != 2:
        raise ValueError(f"the weights must be 2-D, got shapes {Wh.shape} and {Wo.shape}")
    n_sym, n_hidden = Wo.shape[0], Wo.shape[1] - 1
    if n_hidden < 1 or Wh.shape != (n_hidden, n_sym + n_hidden + 1):
        raise ValueError(f"hidden_weights must have shape (n_hidden, n_symbols + n_hidden + 1)"
                         f" and output_weights (n_symbols, n_hidden + 1); got {Wh.shape} and "
                         f"{Wo.shape}")
    s, d = _check_sequence([symbol, target], n_sym, "(symbol, target)")
    c = np.ascontiguousarray(np.asarray(context, dtype=float))
    if c.shape != (n_hidden,):
        raise ValueError(f"context must have shape ({n_hidden},), got {c.shape}")
    return Wh, Wo, int(s), int(d), c


def pattern_loss(hidden_weights, output_weights, symbol, target, context) -> float:
    """One-step loss ``E = 1/2 sum_k (y_k - d_k)^2`` of predicting ``target`` after ``symbol``.

    ``context`` is the previous hidden state (``n_hidden`` values); the weights are laid out
    as :attr:`ElmanNetwork.hidden_weights_` and :attr:`ElmanNetwork.output_weights_`.
    """
    Wh, Wo, s, d, c = _pattern_args(hidden_weights, output_weights, symbol, target, context)
    h, y = np.empty(Wh.shape[0]), np.empty(Wo.shape[0])
    _forward(Wh, Wo, s, c, h, y)
    e = y.copy()
    e[d] -= 1.0
    return float(0.5 * e @ e)


def gradient(hidden_weights, output_weights, symbol, target, context):
    """``(E, dE/dhidden_weights, dE/doutput_weights)`` of :func:`pattern_loss`.

    This is the very kernel training uses: backpropagation with the context held fixed (the
    one-step truncation of Elman's training), so a finite-difference check of it checks the
    training rule.
    """
    Wh, Wo, s, d, c = _pattern_args(hidden_weights, output_weights, symbol, target, context)
    h, y, dh = np.empty(Wh.shape[0]), np.empty(Wo.shape[0]), np.empty(Wh.shape[0])
    gWh, gWo = np.empty_like(Wh), np.empty_like(Wo)
    _forward(Wh, Wo, s, c, h, y)
    sse = _backward(Wh, Wo, s, d, c, h, y, gWh, gWo, dh)
    return 0.5 * float(sse), gWh, gWo


# ---------------------------------------------------------------------- state partitioning
def partition_cells(H, n_intervals: int) -> np.ndarray:
    """Interval index of every activation in ``H`` (values in ``[0, 1]``), same shape, int.

    ``[0, 1]`` is cut into ``n_intervals`` equal intervals ``[i/q, (i+1)/q)``; the value 1.0
    goes in the last one.
    """
    q = _check_int(n_intervals, "n_intervals", 1)
    H = np.asarray(H, dtype=float)
    if not np.all(np.isfinite(H)) or np.any((H < 0.0) | (H > 1.0)):
        raise ValueError("activations must be finite and within [0, 1]")
    return np.minimum(np.floor(H * q), q - 1).astype(np.int64)


def partition_cell(h, n_intervals: int) -> tuple[int, ...]:
    """The partition cell of one hidden state ``h``: the tuple of its units' interval indices."""
    h = np.asarray(h, dtype=float)
    if h.ndim != 1:
        raise ValueError(f"h must be one hidden state (1-D), got shape {h.shape}")
    return tuple(int(i) for i in partition_cells(h, n_intervals))


def partition_transitions(net: ElmanNetwork, sequences, n_intervals: int):
    """Dynamic state partitioning (Giles et al. 1992; thesis Sect. 3.3).

    Every hidden unit's ``[0, 1]`` range is divided into ``n_intervals`` equal intervals (1.0
    goes in the last); a *cell* is the tuple of the interval indices of all hidden units, so
    there are at most ``n_intervals ** n_hidden`` cells. The network reads each sequence from
    its initial context; reading symbol ``s_t`` takes it from the cell of ``h_{t-1}`` to the
    cell of ``h_t``.

    Returns
    -------
    initial_cell : tuple of int
        The cell of the initial context (the state before anything is read).
    triples : set of (tuple, int, tuple)
        Every observed transition ``(from_cell, symbol, to_cell)``.
    """
    if not isinstance(net, ElmanNetwork):
        raise TypeError(f"net must be an ElmanNetwork, got {type(net).__name__}")
    net._check_fitted()
    q = _check_int(n_intervals, "n_intervals", 1)
    arrays, _, _ = _check_sequences(sequences, net.n_symbols)
    initial = partition_cell(net.initial_state(), q)
    triples = set()
    for seq in arrays:
        cells = [tuple(int(v) for v in row) for row in partition_cells(net.hidden_states(seq), q)]
        prev = initial
        for s, cell in zip(seq.tolist(), cells):
            triples.add((prev, s, cell))
            prev = cell
    return initial, triples
