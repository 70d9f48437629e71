//! The arm's delay, measured while it moves: from a setpoint the control loop computed (at its
//! tick's time) to the arm's measured joints being there, s.
//!
//! The board prediction looks ahead by this delay. A model of it (the sim arm's lag, or the
//! Elite controller's transparent-transmission look-ahead) misses what it cannot know: where the
//! controller's play cycle falls against the control ticks (up to one period of waiting, a
//! different amount on every run), how many points its buffer settled at, transport time. On
//! the EC emulator the delay measured this way ranged over 28.5–35.5 ms in five runs of the same
//! session while the model says 24.9 ms, and the pen error grew with the mismatch.
//!
//! Method: for every candidate delay on a 1 ms grid up to a maximum, the squared joint distance
//! between the measured joints and the setpoint history interpolated that long before the
//! measurement, averaged with exponential forgetting; the estimate is the minimum, refined by a
//! parabola through its neighbours. While the arm is nearly still the cost curve is flat and the
//! estimate is kept, not updated; a minimum at either end of the range is no estimate (the true
//! delay may lie beyond it). No allocation after construction.

use std::collections::VecDeque;

use crate::arm::JointsRad;

/// Grid step of the candidate delays, s.
const STEP_S: f64 = 0.001;
/// Forgetting time constant of the cost curve, s.
const FORGET_S: f64 = 2.0;
/// No estimate from less than this much feedback since the (re)start, s.
const MIN_OBSERVED_S: f64 = 0.25;
/// The curve is informative when its minimum is below this fraction of its mean (a still arm
/// gives a flat curve, a moving one a deep valley at its delay).
const CONTRAST: f64 = 0.25;

/// Online estimate of the arm's delay (see the module docs).
#[derive(Debug, Clone)]
pub struct ArmDelayEstimator {
    period_s: f64,
    /// Longest delay considered, s.
    max_delay_s: f64,
    /// Setpoints of consecutive ticks, newest last, at most `history_len`.
    history: VecDeque<JointsRad>,
    history_len: usize,
    /// Tick time of the newest setpoint in `history`, s.
    newest_t_s: f64,
    /// Forgetting-averaged squared joint error per candidate delay, rad².
    cost: Vec<f64>,
    /// Measurement time of the last feedback used, s.
    last_measured_s: f64,
    /// Time covered by the measurements since the (re)start, s.
    observed_s: f64,
    estimate_s: Option<f64>,
    /// `estimate_s` comes from the measurements since the (re)start.
    measured: bool,
}

impl ArmDelayEstimator {
    /// An estimator for setpoints every `period_s` seconds and delays up to `max_delay_s`
    /// (clamped to 10 ms .. 1 s).
    pub fn new(period_s: f64, max_delay_s: f64) -> Self {
        let period_s = period_s.max(1e-4);
        let max_delay_s = max_delay_s.clamp(0.01, 1.0);
        let history_len = (max_delay_s / period_s).ceil() as usize + 3;
        Self {
            period_s,
            max_delay_s,
            history: VecDeque::with_capacity(history_len),
            history_len,
            newest_t_s: f64::NEG_INFINITY,
            cost: vec![0.0; (max_delay_s / STEP_S).round() as usize + 1],
            last_measured_s: f64::NEG_INFINITY,
            observed_s: 0.0,
            estimate_s: None,
            measured: false,
        }
    }

    /// The setpoint of the tick at `t_s` (session time, s), or `None` when the tick sent none
    /// (the history restarts: interpolation needs one setpoint per tick).
    pub fn record_setpoint(&mut self, t_s: f64, setpoint: Option<&JointsRad>) {
        let Some(q) = setpoint else {
            self.history.clear();
            return;
        };
        if !self.history.is_empty() && (t_s - self.newest_t_s - self.period_s).abs() > 0.25 * self.period_s {
            self.history.clear();
        }
        if self.history.len() >= self.history_len {
            self.history.pop_front();
        }
        self.history.push_back(*q);
        self.newest_t_s = t_s;
    }

    /// Feedback: the arm's joints (rad) as measured at session time `measured_s` (s). Each
    /// measurement counts once; a repeated or older one, or one with a non-finite value, is
    /// ignored.
    pub fn observe(&mut self, measured_s: f64, joints: &JointsRad) {
        if !measured_s.is_finite()
            || measured_s <= self.last_measured_s + 0.25 * self.period_s
            || joints.iter().any(|q| !q.is_finite())
        {
            return;
        }
        let n = self.history.len();
        if n < 2 {
            return;
        }
        let oldest_t_s = self.newest_t_s - (n - 1) as f64 * self.period_s;
        if measured_s - self.max_delay_s < oldest_t_s || measured_s > self.newest_t_s + self.period_s {
            return; // the history does not span every candidate yet
        }
        let dt = if self.last_measured_s.is_finite() { measured_s - self.last_measured_s } else { 0.0 };
        self.last_measured_s = measured_s;
        self.observed_s += dt;
        let keep = (-dt.min(1.0) / FORGET_S).exp();
        let (mut sum, mut best) = (0.0, (0usize, f64::INFINITY));
        for (i, c) in self.cost.iter_mut().enumerate() {
            let at =
                ((measured_s - i as f64 * STEP_S - oldest_t_s) / self.period_s).clamp(0.0, (n - 1) as f64);
            let k = (at.floor() as usize).min(n - 2);
            let w = at - k as f64;
            let (a, b) = (&self.history[k], &self.history[k + 1]);
            let err: f64 = (0..6).map(|j| (a[j] + w * (b[j] - a[j]) - joints[j]).powi(2)).sum();
            *c = keep * *c + (1.0 - keep) * err;
            sum += *c;
            if *c < best.1 {
                best = (i, *c);
            }
        }
        let mean = sum / self.cost.len() as f64;
        if self.observed_s < MIN_OBSERVED_S || mean.is_nan() || mean <= 0.0 || best.1 > CONTRAST * mean {
            return;
        }
        let i = best.0;
        if i == 0 || i + 1 == self.cost.len() {
            return; // at an end of the range: the delay may lie beyond it
        }
        let mut d = i as f64 * STEP_S;
        let (l, m, r) = (self.cost[i - 1], self.cost[i], self.cost[i + 1]);
        let curv = l - 2.0 * m + r;
        if curv > 0.0 {
            d += (0.5 * (l - r) / curv).clamp(-0.5, 0.5) * STEP_S;
        }
        self.estimate_s = Some(d);
        self.measured = true;
    }

    /// Starts measuring afresh after the delay was shortened on purpose by `shift_s` (s): the
    /// estimate becomes the old one less the shift until new measurements replace it; the
    /// setpoint history is kept.
    pub fn restart(&mut self, shift_s: f64) {
        self.cost.iter_mut().for_each(|c| *c = 0.0);
        self.last_measured_s = f64::NEG_INFINITY;
        self.observed_s = 0.0;
        self.estimate_s = self.estimate_s.map(|d| (d - shift_s).max(0.0));
        self.measured = false;
    }

    /// Whether [`Self::delay_s`] comes from measurements since the last (re)start (else it is
    /// the shifted estimate from before it, or none).
    pub fn is_measured(&self) -> bool {
        self.measured
    }

    /// The measured delay, s, once the arm has moved enough to tell.
    pub fn delay_s(&self) -> Option<f64> {
        self.estimate_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Joints of a smooth motion at time `t` (s).
    fn motion(t: f64) -> JointsRad {
        let mut q = [0.0; 6];
        for (j, v) in q.iter_mut().enumerate() {
            *v = 0.3 * (1.3 * t + j as f64).sin() + 0.05 * t;
        }
        q
    }

    fn run(true_delay_s: f64, seconds: f64) -> ArmDelayEstimator {
        let period = 0.008;
        let mut e = ArmDelayEstimator::new(period, 0.08);
        let ticks = (seconds / period) as usize;
        for k in 0..ticks {
            let t = k as f64 * period;
            e.record_setpoint(t, Some(&motion(t)));
            // Feedback measured 3 ms before the tick, the arm `true_delay_s` behind the setpoints.
            let measured = t - 0.003;
            e.observe(measured, &motion(measured - true_delay_s));
        }
        e
    }

    #[test]
    fn finds_the_delay_of_a_moving_arm_between_grid_points() {
        for d in [0.0124, 0.0287, 0.0455] {
            let got = run(d, 3.0).delay_s().expect("an estimate");
            assert!((got - d).abs() < 0.0005, "true {d} s, estimated {got} s");
        }
    }

    #[test]
    fn a_still_arm_gives_no_estimate() {
        let mut e = ArmDelayEstimator::new(0.008, 0.08);
        for k in 0..400 {
            let t = k as f64 * 0.008;
            e.record_setpoint(t, Some(&[0.1; 6]));
            e.observe(t - 0.002, &[0.1; 6]);
        }
        assert_eq!(e.delay_s(), None);
    }

    #[test]
    fn a_gap_in_the_setpoints_restarts_the_history_and_keeps_the_estimate() {
        let mut e = run(0.02, 2.0);
        let before = e.delay_s().expect("an estimate");
        e.record_setpoint(2.0, None);
        e.observe(2.0, &motion(1.98));
        assert_eq!(e.delay_s(), Some(before));
        assert!(e.history.is_empty());
    }

    #[test]
    fn a_delay_beyond_the_range_gives_no_estimate() {
        assert_eq!(run(0.095, 3.0).delay_s(), None);
    }

    #[test]
    fn a_restart_shifts_the_estimate_until_measured_again() {
        let mut e = run(0.03, 2.0);
        let before = e.delay_s().expect("an estimate");
        assert!(e.is_measured());
        e.restart(0.008);
        assert!(!e.is_measured());
        assert!((e.delay_s().expect("kept") - (before - 0.008)).abs() < 1e-12);
    }

    #[test]
    fn the_estimate_follows_a_change_of_delay() {
        let period = 0.008;
        let mut e = ArmDelayEstimator::new(period, 0.08);
        for k in 0..1500 {
            let t = k as f64 * period;
            let d = if t < 4.0 { 0.020 } else { 0.032 };
            e.record_setpoint(t, Some(&motion(t)));
            e.observe(t - 0.001, &motion(t - 0.001 - d));
        }
        let got = e.delay_s().expect("an estimate");
        assert!((got - 0.032).abs() < 0.001, "estimated {got} s");
    }
}
