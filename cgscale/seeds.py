"""Deterministic seeds derived from the campaign seed and a run's sample seed.

Seeds depend on the campaign seed and the sample seed only, not on the scale
factor or the rule: the runs of one sample at different h share their seeds, so
in mode ``exact`` the h-scaled twin is built from the same random numbers.
LIGGGHTS refuses seeds that are not primes above 10000; :func:`liggghts_seed`
returns such a prime, below 2^31 so it fits LIGGGHTS's int.
"""

from __future__ import annotations

import hashlib

LIGGGHTS_SEED_MIN = 10_007  # the smallest prime above 10000
LIGGGHTS_SEED_MAX = 2**31 - 1


def derived_seed(campaign_seed: int, seed: int, purpose: str) -> int:
    """A 63-bit integer from sha256 of ``campaign_seed:seed:purpose``."""
    digest = hashlib.sha256(f"{campaign_seed}:{seed}:{purpose}".encode()).digest()
    return int.from_bytes(digest[:8], "big") >> 1


def is_prime(n: int) -> bool:
    """Deterministic Miller-Rabin, exact for n < 3.3e24."""
    if n < 2:
        return False
    small = (2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41)
    for p in small:
        if n % p == 0:
            return n == p
    d, r = n - 1, 0
    while d % 2 == 0:
        d //= 2
        r += 1
    for a in small:
        x = pow(a, d, n)
        if x in (1, n - 1):
            continue
        for _ in range(r - 1):
            x = pow(x, 2, n)
            if x == n - 1:
                break
        else:
            return False
    return True


def next_prime(n: int) -> int:
    """The smallest prime >= n."""
    candidate = max(n, 2)
    while not is_prime(candidate):
        candidate += 1
    return candidate


def liggghts_seed(campaign_seed: int, seed: int, purpose: str = "liggghts") -> int:
    """A prime in [10007, 2^31) derived from the campaign seed and the sample seed."""
    span = LIGGGHTS_SEED_MAX - LIGGGHTS_SEED_MIN - 2000  # room for the prime search
    start = LIGGGHTS_SEED_MIN + derived_seed(campaign_seed, seed, purpose) % span
    return next_prime(start)
