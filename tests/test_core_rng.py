"""The counter-based draws (``core.rng``) keep their values: the published results depend on them.

The numbers below were drawn by the implementation these results were produced with; a change
of the hash, the counter, the salts or the float conversion shows up here.
"""

import numpy as np

from uav_chase_env.core import rng
from uav_chase_env.core.rng import Stream

KEYS = [258863698125685209, 5770591542855536169, 1514737344167019655]


def _keys():
    return rng.episode_keys(np.arange(3, dtype=np.uint64), np.arange(3, dtype=np.uint64))


def test_episode_keys_and_salts_are_unchanged():
    assert _keys().tolist() == KEYS
    assert hex(int(rng.stream_salt(Stream.JITTER))) == "0x6480370d903a90c2"
    assert rng.episode_keys(np.array([2], dtype=np.uint64), np.array([2], dtype=np.uint64))[0] == KEYS[2]


def test_draws_are_unchanged():
    k = _keys()
    assert rng.hash_u64(k[:1], 21, 3)[0].tolist() == [
        16074770657132953589, 5797235573482376306, 6990011263188053296]
    assert rng.uniform(k, Stream.WIND, (2,)).tolist() == [
        [0.028865773071887424, 0.2984503708543099],
        [0.9984644729573888, 0.47594510768797105],
        [0.662340134333085, 0.13817633596558565]]
    assert rng.uniform_at(k[:, None], rng.stream_salt(Stream.POS_NOISE), np.array([[0, 7]])).tolist() == [
        [0.37691785580739756, 0.36608031140737274],
        [0.6262170993535813, 0.5320354030367868],
        [0.13527630747871822, 0.8967665760776645]]


def test_uniform_is_hash_u64_top_bits_and_column_functions_compose():
    k = _keys()
    h = rng.hash_u64(k, Stream.ROUTE, 5)
    np.testing.assert_array_equal(rng.uniform(k, Stream.ROUTE, (5,)), (h >> np.uint64(11)) * 2.0**-53)
    np.testing.assert_array_equal(h, rng.hash_at(k[:, None], rng.stream_salt(Stream.ROUTE), np.arange(5)))
    np.testing.assert_array_equal(rng.to_unit(h), rng.uniform(k, Stream.ROUTE, (5,)))


def test_draws_do_not_modify_their_inputs_or_warn():
    k = _keys()
    before = k.copy()
    with np.errstate(all="raise"):
        rng.uniform_at(k, rng.stream_salt(Stream.INIT), np.arange(3))
        rng.uniform(k, Stream.INIT, (4,))
        rng.episode_keys(k, k)
    np.testing.assert_array_equal(k, before)
