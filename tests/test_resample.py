import numpy as np
import pytest

from pfslam.resample import copy_counts, effective_sample_size, multinomial, stratified, systematic

RESAMPLERS = [stratified, systematic, multinomial]


def test_systematic_keeps_each_particle_floor_or_ceil_times():
    rng = np.random.default_rng(0)
    for trial in range(300):
        n = int(rng.integers(1, 60))
        w = rng.dirichlet(np.full(n, rng.choice([0.05, 0.5, 5.0])))
        idx = systematic(w, rng)
        counts = np.bincount(idx, minlength=n)
        assert counts.sum() == n
        assert np.all(counts >= np.floor(n * w) - 1e-9) and np.all(counts <= np.ceil(n * w) + 1e-9), (trial, w, counts)


def test_stratified_keeps_each_particle_within_two_of_its_share():
    # one draw per stratum: a particle spanning s strata (partly) gets between floor-1 and ceil+1 copies
    rng = np.random.default_rng(1)
    for _ in range(200):
        n = int(rng.integers(1, 60))
        w = rng.dirichlet(np.ones(n))
        counts = np.bincount(stratified(w, rng), minlength=n)
        assert counts.sum() == n
        assert np.all(np.abs(counts - n * w) < 2.0)


@pytest.mark.parametrize("fn", RESAMPLERS)
def test_resamplers_are_unbiased(fn):
    # the mean number of copies of each particle is N w (statistics over many draws)
    rng = np.random.default_rng(2)
    w = np.array([0.5, 0.3, 0.15, 0.05, 0.0])
    counts = np.mean([np.bincount(fn(w, rng), minlength=5) for _ in range(4000)], axis=0)
    assert np.allclose(counts, 5 * w, atol=0.06)
    assert counts[-1] == 0.0  # a zero weight is never drawn


@pytest.mark.parametrize("fn", RESAMPLERS)
def test_one_particle_and_one_dominant_weight(fn):
    rng = np.random.default_rng(3)
    assert fn([1.0], rng).tolist() == [0]
    w = np.zeros(100)
    w[37] = 1.0
    assert np.all(fn(w, rng) == 37)


@pytest.mark.parametrize("fn", [stratified, systematic])
def test_equal_weights_give_every_particle_once(fn):
    rng = np.random.default_rng(4)
    for n in (1, 2, 3, 7, 2000):
        assert np.array_equal(fn(np.full(n, 1.0 / n), rng), np.arange(n))


def test_clamped_cumulative_sum_never_walks_past_the_end():
    # weights whose float cumsum ends below 1: the last position must still land on the last particle
    n = 10
    w = np.full(n, 0.1)
    assert np.cumsum(w)[-1] < 1.0
    for seed in range(50):
        idx = systematic(w, np.random.default_rng(seed))
        assert idx.max() <= n - 1


def test_multinomial_variance_is_larger_than_systematic():
    rng = np.random.default_rng(5)
    w = rng.dirichlet(np.ones(50))
    var = {}
    for fn in (systematic, multinomial):
        c = np.array([np.bincount(fn(w, rng), minlength=50) for _ in range(500)])
        var[fn.__name__] = c.var(axis=0).mean()
    assert var["systematic"] < 0.3 < var["multinomial"]


@pytest.mark.parametrize("fn", RESAMPLERS)
def test_bad_weights_are_refused(fn):
    rng = np.random.default_rng(6)
    with pytest.raises(ValueError, match="sum to 1"):
        fn([0.2, 0.2], rng)
    with pytest.raises(ValueError, match="NaN"):
        fn([np.nan, 1.0], rng)
    with pytest.raises(ValueError, match="non-negative"):
        fn([-0.5, 1.5], rng)
    with pytest.raises(ValueError, match="non-empty"):
        fn([], rng)


def test_determinism():
    w = np.random.default_rng(7).dirichlet(np.ones(30))
    a = stratified(w, np.random.default_rng(0))
    b = stratified(w, np.random.default_rng(0))
    assert np.array_equal(a, b)


def test_effective_sample_size():
    assert effective_sample_size(np.full(8, 1 / 8)) == pytest.approx(8.0)
    assert effective_sample_size([0.5, 0.5, 0.0, 0.0]) == pytest.approx(2.0)
    assert effective_sample_size([1.0]) == 1.0
    with pytest.raises(ValueError):
        effective_sample_size([0.3, 0.3])


@pytest.mark.parametrize("fn", RESAMPLERS)
def test_copy_counts_is_the_bincount_of_repeated_resamplings(fn):
    w = np.random.default_rng(8).dirichlet(np.ones(12))
    counts = copy_counts(fn, w, 50, np.random.default_rng(0))
    rng = np.random.default_rng(0)
    ref = np.stack([np.bincount(fn(w, rng), minlength=12) for _ in range(50)])
    assert counts.dtype == np.int64 and counts.shape == (50, 12)
    assert np.array_equal(counts, ref)
    assert np.all(counts.sum(axis=1) == 12)


def test_copy_counts_statistics():
    w = np.array([0.55, 0.3, 0.1, 0.05])
    sys_counts = copy_counts(systematic, w, 4000, np.random.default_rng(1))
    assert np.all((sys_counts >= np.floor(4 * w)) & (sys_counts <= np.ceil(4 * w)))
    multi = copy_counts(multinomial, w, 4000, np.random.default_rng(2))
    assert np.allclose(multi.mean(axis=0), 4 * w, atol=0.05)  # unbiased
    assert np.allclose(multi.var(axis=0), 4 * w * (1 - w), rtol=0.1)  # binomial variance
    assert np.array_equal(copy_counts(stratified, [1.0, 0.0], 3, np.random.default_rng(3)), [[2, 0]] * 3)


def test_copy_counts_refuses_bad_arguments():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="trials"):
        copy_counts(systematic, [0.5, 0.5], 0, rng)
    with pytest.raises(ValueError, match="sum to 1"):
        copy_counts(systematic, [0.5, 0.6], 3, rng)
