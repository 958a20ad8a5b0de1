"""Delay and loss as the formation laws see them: the formulas scripts/link-study
compares with its runs (README, "Link study").

Under a link model (common/link/lockstep_links.hpp) a follower acts at
t_k = k dt on the newest state of each robot it follows that has arrived by
t_k; its own pose is its own, never sent. A state sent at t_j with a fixed
one-way delay tau over `hops` link messages (1: the leader's state; 2: a
follower's state, up to the leader and relayed down) arrives at
t_j + hops tau and is first used at the first step at or after that, so
the data a follower uses is a whole number of steps old.

What the delay does to the loop: the SBC and SSC laws (common/formation/)
drive the follower's castor point q with the velocity the formation point
would have if the leaders kept their last received state, plus the gains
times the offset from that point. With p(t) the formation point of the
leaders' actual poses and a the age of their states, p(t - a) is the point
the law steers to, and the castor-point error e = p(t) - q(t) obeys, near
the target (K = diag(k_1, k_2) in the separation / bearing directions),

    e' = -K e(t) + K (p(t) - p(t - a)) + (p'(t) - p'(t - a)).

The feedback term is e(t), not e(t - a): the follower's own pose is current,
so the delay is not inside the loop; it is a known, bounded input, and
e(t) = p(t) - p(t - a) solves the equation exactly (the follower converges
onto the formation point of a seconds ago, whatever K). So the loop has no
delay margin from k_1, k_2: it converges, with the lag error |p(t) - p(t - a)|
(lag_error()), at every delay; only the held input's own bound
k dt < 2 (the zero-order hold over dt, delayed_loop_margin with m = 0)
limits it. What does stop it is the stale-state rule: when the age passes
stale_after the follower brakes or holds (stale_margin()).

The classical margin of a loop that is closed through the link,
e' = -k e(t - tau) (stable iff k tau < pi / 2), and its sampled form with
the input held over dt and the data m steps old, e_{n+1} = e_n - k dt e_{n-m}
(stable iff 0 < k dt < 2 sin(pi / (2 (2m + 1))), Levin and May 1976), are
here for the comparison: they are what a follower would stand if it used a
delayed copy of its own pose.
"""

import math

import numpy as np

_EPS = 1e-9  # relative slack for delays that are whole multiples of dt


def data_age(delay, dt, hops=1):
    """Age [s] of the state a follower uses when it travels `hops` link
    messages of a fixed one-way `delay` [s] each, without loss or jitter:
    ceil(hops delay / dt) dt."""
    if delay < 0 or dt <= 0 or hops < 1:
        raise ValueError(f"data_age({delay}, {dt}, {hops}): need delay >= 0, dt > 0, hops >= 1")
    return max(math.ceil(hops * delay / dt - _EPS), 0) * dt


def stale_margin(stale_after, dt, hops=1):
    """The largest fixed one-way delay [s] at which a state over `hops`
    messages is still fresh (data_age <= stale_after): hops tau <= M dt with
    M = floor(stale_after / dt)."""
    if stale_after <= 0 or dt <= 0 or hops < 1:
        raise ValueError(f"stale_margin({stale_after}, {dt}, {hops}): need positive values")
    return math.floor(stale_after / dt + _EPS) * dt / hops


def continuous_delay_margin(k):
    """e' = -k e(t - tau) is stable iff k tau < pi / 2: the largest tau [s]."""
    if k <= 0:
        raise ValueError(f"continuous_delay_margin({k}): need k > 0")
    return math.pi / (2.0 * k)


def delayed_loop_stable(k, dt, m):
    """Whether e_{n+1} = e_n - k dt e_{n-m} (input held over dt, feedback m
    steps old) is asymptotically stable: 0 < k dt < 2 sin(pi / (2 (2m + 1)))."""
    if m < 0:
        raise ValueError(f"delayed_loop_stable: m = {m} must be >= 0")
    return 0.0 < k * dt < 2.0 * math.sin(math.pi / (2.0 * (2 * m + 1)))


def delayed_loop_margin(k, dt):
    """The largest feedback age m dt [s] at which the sampled loop
    e_{n+1} = e_n - k dt e_{n-m} is stable; None when even m = 0 is not
    (k dt >= 2). Tends to pi / (2 k) as dt -> 0."""
    if k <= 0 or dt <= 0:
        raise ValueError(f"delayed_loop_margin({k}, {dt}): need k > 0, dt > 0")
    if not delayed_loop_stable(k, dt, 0):
        return None
    # 2 sin(pi / (2 (2m + 1))) decreases in m: the bound on m in closed form,
    # then checked against the condition itself (rounding at the boundary).
    m = max(int(math.floor((math.pi / (2.0 * math.asin(k * dt / 2.0)) - 1.0) / 2.0)), 0)
    while m > 0 and not delayed_loop_stable(k, dt, m):
        m -= 1
    while delayed_loop_stable(k, dt, m + 1):
        m += 1
    return m * dt


def mean_age_under_loss(dt, losses, base_steps=0):
    """Mean age [s] of the oldest of the states a follower uses when each
    followed robot's state reaches it with probability 1 - q_i at each step,
    independently (q_i the loss of its whole path: 1 - (1 - p_up)(1 - p_down)
    for a relayed state), every message `base_steps` steps late: the held
    state of robot i is G_i more steps old, P(G_i >= n) = q_i^n, so
    E[max_i G_i] = sum_{n >= 1} (1 - prod_i (1 - q_i^n))."""
    if not losses or any(not 0.0 <= q < 1.0 for q in losses):
        raise ValueError(f"mean_age_under_loss: losses {losses} must be in [0, 1)")
    total, n = 0.0, 1
    while True:
        term = 1.0 - math.prod(1.0 - q ** n for q in losses)
        total += term
        if term < 1e-15:
            break
        n += 1
    return (base_steps + total) * dt


def path_loss(*losses):
    """Loss probability of a path of independent messages: 1 - prod (1 - p)."""
    return 1.0 - math.prod(1.0 - p for p in losses)


def lag_error(t, x, y, age):
    """|p(t) - p(t - age)| for a path p sampled at times t (increasing), at
    every t >= t[0] + age (linear interpolation): the formation error a
    follower converges to when its leaders' states are `age` old. Returns
    (times, errors)."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    keep = t >= t[0] + age - _EPS
    tk = t[keep]
    xo = np.interp(tk - age, t, x)
    yo = np.interp(tk - age, t, y)
    return tk, np.hypot(x[keep] - xo, y[keep] - yo)


def delayed_ages(delay, dt, steps, followed_hops):
    """The data age at every step k = 0..steps that a follower acts on (not
    waiting), with a fixed one-way `delay` and no loss or jitter, computed as
    the link model does it in doubles (common/link/): the state of step j of
    a robot `h` messages away arrives at fl(...fl(j dt + delay)... + delay)
    (h additions: the leader relays a follower's state when it arrives), is
    held from the first step t_k >= that, and the age is
    max over followed robots of t_k - j dt. At a delay that is a whole
    multiple of dt the rounding of t_j + delay puts some states one step
    later than ceil(h delay / dt) dt. Returns (ages, first step acting)."""
    k = np.arange(steps + 1, dtype=np.int64)
    t = k.astype(float) * dt
    held = []
    for h in followed_hops:
        arrival = t.copy()
        for _ in range(h):
            arrival = arrival + delay
        # newest j with arrival_j <= t_k (arrival is nondecreasing in j)
        held.append(np.searchsorted(arrival, t, side="right") - 1)
    held = np.array(held)
    acting = np.all(held >= 0, axis=0)
    ages = np.max(t[None, :] - held.astype(float) * dt, axis=0)
    return ages[acting], int(np.argmax(acting)) if acting.any() else None
