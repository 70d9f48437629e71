//! Transparent transmission (透传): the controller plays a FIFO of joint points, one every `t` ms,
//! smoothed over `lookahead` ms. One `tt_put_servo_joint_to_buf` per control tick; with
//! `response_enable` 0 the controller does not answer them, so sending never waits on the
//! network. At the end, or on any fault, the buffer is cleared and the arm stopped.
//!
//! Buffer depth is estimated on this side from points sent and the play rate (the controller
//! does not report it): `sent − (elapsed − lookahead) / t`.

use std::time::{Duration, Instant};

use serde_json::{Value, json};

use super::client::{RpcConn, as_bool, as_i64};
use super::rpc::num;
use crate::arm::{ArmError, JointsRad};

/// Transparent-transmission settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TtParams {
    /// Smoothing window, ms (10..1000).
    pub lookahead_ms: f64,
    /// Sample period = the control period, ms (2..100).
    pub t_ms: f64,
    /// Smoothing gain (0..1).
    pub smoothness: f64,
    /// Ask for a reply to every point.
    pub response_enable: bool,
}

/// Counters of one stream.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StreamStats {
    /// Points sent.
    pub sent: u64,
    /// Estimated points waiting in the controller's buffer now.
    pub depth_estimate: f64,
    /// Estimated latency from sending a point to its being played, ms.
    pub latency_estimate_ms: f64,
    /// Longest time spent sending one point, µs.
    pub max_send_us: u64,
}

/// An open transparent-transmission stream.
#[derive(Debug)]
pub struct TtStream {
    params: TtParams,
    first_sent: Option<Instant>,
    stats: StreamStats,
}

impl TtStream {
    /// Enters transparent transmission: if the controller is already in it, clears the buffer
    /// first (as the vendor SDK does), then `transparent_transmission_init`.
    pub async fn start(rpc: &mut RpcConn, params: TtParams) -> Result<Self, ArmError> {
        let state = rpc.call("get_transparent_transmission_state", None).await?;
        if as_i64("get_transparent_transmission_state", &state)? == 1 {
            rpc.call("tt_clear_servo_joint_buf", Some(json!({"clear": 0}))).await?;
            // The SDK sleeps 0.5 s here; poll instead, up to that long.
            let until = Instant::now() + Duration::from_millis(500);
            while Instant::now() < until {
                let s = rpc.call("get_transparent_transmission_state", None).await?;
                if as_i64("get_transparent_transmission_state", &s)? == 0 {
                    break;
                }
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
        }
        let p = json!({
            "lookahead": num(params.lookahead_ms),
            "t": num(params.t_ms),
            "smoothness": num(params.smoothness),
            "response_enable": i32::from(params.response_enable),
        });
        let ok = rpc.call("transparent_transmission_init", Some(p)).await?;
        if !as_bool("transparent_transmission_init", &ok)? {
            return Err(ArmError::Refused {
                call: "transparent_transmission_init".into(),
                message: "returned false".into(),
            });
        }
        Ok(Self { params, first_sent: None, stats: StreamStats::default() })
    }

    /// The request parameters of one point (6 joints, degrees).
    pub fn point_params(setpoint_rad: &JointsRad) -> Value {
        let deg: Vec<Value> = setpoint_rad.iter().map(|q| Value::from(q.to_degrees())).collect();
        json!({ "targetPos": deg })
    }

    /// Sends one point (radians; converted to degrees on the wire).
    pub async fn put(&mut self, rpc: &mut RpcConn, setpoint_rad: &JointsRad) -> Result<(), ArmError> {
        let started = Instant::now();
        let p = Self::point_params(setpoint_rad);
        if self.params.response_enable {
            let ok = rpc.call("tt_put_servo_joint_to_buf", Some(p)).await?;
            if !as_bool("tt_put_servo_joint_to_buf", &ok)? {
                return Err(ArmError::Refused {
                    call: "tt_put_servo_joint_to_buf".into(),
                    message: "returned false".into(),
                });
            }
        } else {
            rpc.send_no_reply("tt_put_servo_joint_to_buf", Some(p)).await?;
        }
        let now = Instant::now();
        let first = *self.first_sent.get_or_insert(now);
        self.stats.sent += 1;
        self.stats.max_send_us = self.stats.max_send_us.max(now.duration_since(started).as_micros() as u64);
        let elapsed_ms = now.duration_since(first).as_secs_f64() * 1000.0;
        let played = ((elapsed_ms - self.params.lookahead_ms) / self.params.t_ms).max(0.0);
        self.stats.depth_estimate = (self.stats.sent as f64 - played).max(0.0);
        self.stats.latency_estimate_ms = self.stats.depth_estimate * self.params.t_ms;
        Ok(())
    }

    /// The counters so far.
    pub fn stats(&self) -> StreamStats {
        self.stats
    }

    /// Ends the stream: clears the buffer and stops the arm.
    pub async fn finish(rpc: &mut RpcConn) -> Result<(), ArmError> {
        let cleared = rpc.call("tt_clear_servo_joint_buf", Some(json!({"clear": 0}))).await;
        let stopped = rpc.call("stop", None).await;
        cleared?;
        stopped?;
        Ok(())
    }
}
