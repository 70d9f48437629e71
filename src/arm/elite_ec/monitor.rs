//! The 8056 monitor packet: codec (both directions) and the client task that keeps the latest
//! state.
//!
//! Layout (big-endian, packed, field by field): see `shared/reference/elite-protocol.md` §2. The
//! first u32 is the packet length (`MessageSize`, 1024 on current firmware); the last 4 bytes are
//! the tail `0xEC8056EC`. Old firmware sends shorter packets: every field after `robotMode` is
//! optional and decoded only when the packet is long enough to hold it.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use tokio::io::AsyncReadExt;
use tokio::net::TcpStream;

/// The tail word every valid packet ends with.
pub const TAIL: u32 = 0xEC80_56EC;
/// Length of a current-firmware packet, bytes.
pub const FULL_LEN: usize = 1024;
/// Shortest packet accepted: the fields up to and including `robotMode`, plus the tail.
pub const MIN_LEN: usize = 285 + 4 + 4;
/// Longest packet accepted.
pub const MAX_LEN: usize = 4096;
/// The controller's packet period.
pub const PERIOD: Duration = Duration::from_millis(8);

/// One decoded monitor packet. Joints in degrees, positions in mm, as on the wire.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MonitorPacket {
    /// Controller time, ms since the epoch.
    pub timestamp_ms: u64,
    /// 0 step, 1 cycle, 2 continuous.
    pub autorun_cycle_mode: u8,
    /// Joint angles, degrees (6 + 2 external axes).
    pub joints_deg: [f64; 8],
    /// TCP pose in the base frame `[x, y, z, rx, ry, rz]`, mm and rad.
    pub tcp_pose: [f64; 6],
    /// TCP pose in the user frame.
    pub user_pose: [f64; 6],
    /// Joint torques.
    pub torque: [f64; 8],
    /// Robot state: 0 stop, 1 pause, 2 e-stop, 3 running, 4 error, 5 collision.
    pub robot_state: i32,
    /// Servo ready (1 = on).
    pub servo_ready: i32,
    /// Motors synchronised and allowed to run.
    pub can_motor_run: i32,
    /// Motor speeds.
    pub motor_speed: [i32; 8],
    /// 0 teach, 1 play, 2 remote.
    pub robot_mode: i32,
    /// Analog inputs (absent on old firmware, likewise every field below).
    pub analog_input: Option<[f64; 3]>,
    /// Analog outputs.
    pub analog_output: Option<[f64; 5]>,
    /// Digital inputs, bit mask.
    pub digital_input: Option<u64>,
    /// Digital outputs, bit mask.
    pub digital_output: Option<u64>,
    /// Collision flag.
    pub collision: Option<u8>,
    /// Flange pose in the base frame.
    pub flange_pose: Option<[f64; 6]>,
    /// Flange pose in the user frame.
    pub user_flange_pose: Option<[f64; 6]>,
    /// Emergency stop state (1 = pressed).
    pub emergency_stop: Option<u8>,
    /// TCP speed, mm/s.
    pub tcp_speed: Option<f64>,
    /// Joint speeds, deg/s.
    pub joint_speed_deg_s: Option<[f64; 8]>,
    /// TCP acceleration.
    pub tcp_acc: Option<f64>,
    /// Joint accelerations.
    pub joint_acc: Option<[f64; 8]>,
    /// Joint temperatures.
    pub joint_temperature: Option<[f64; 6]>,
    /// Joint torques (sensor).
    pub joint_torque: Option<[f64; 6]>,
    /// External joint torques.
    pub ext_joint_torque: Option<[f64; 6]>,
    /// External TCP force in the tool frame.
    pub ext_tcp_force_in_tool: Option<[f64; 6]>,
    /// Drag (free-drive) state.
    pub drag_state: Option<u8>,
}

/// Why a packet was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MonitorError {
    /// The length word is out of range.
    #[error("monitor packet length {0} out of range {MIN_LEN}..={MAX_LEN}")]
    BadLength(usize),
    /// Fewer bytes than the length word says.
    #[error("monitor packet truncated: {got} of {want} bytes")]
    Truncated {
        /// Bytes present.
        got: usize,
        /// Bytes announced.
        want: usize,
    },
    /// The last 4 bytes are not `0xEC8056EC`.
    #[error("monitor packet tail {0:#010x} is not 0xec8056ec")]
    BadTail(u32),
    /// Socket error or closed.
    #[error("monitor connection: {0}")]
    Io(String),
}

struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
    end: usize,
}

impl Reader<'_> {
    fn has(&self, n: usize) -> bool {
        self.pos + n <= self.end
    }
    fn bytes<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        out.copy_from_slice(&self.b[self.pos..self.pos + N]);
        self.pos += N;
        out
    }
    fn u8(&mut self) -> u8 {
        self.bytes::<1>()[0]
    }
    fn i32(&mut self) -> i32 {
        i32::from_be_bytes(self.bytes())
    }
    fn u64(&mut self) -> u64 {
        u64::from_be_bytes(self.bytes())
    }
    fn f64(&mut self) -> f64 {
        f64::from_be_bytes(self.bytes())
    }
    fn f64s<const N: usize>(&mut self) -> [f64; N] {
        std::array::from_fn(|_| self.f64())
    }
    fn i32s<const N: usize>(&mut self) -> [i32; N] {
        std::array::from_fn(|_| self.i32())
    }
    fn opt<T>(&mut self, n: usize, f: impl FnOnce(&mut Self) -> T) -> Option<T> {
        if self.has(n) { Some(f(self)) } else { None }
    }
}

/// Decodes one whole packet (length word to tail).
pub fn decode(b: &[u8]) -> Result<MonitorPacket, MonitorError> {
    if b.len() < 4 {
        return Err(MonitorError::Truncated { got: b.len(), want: 4 });
    }
    let len = u32::from_be_bytes([b[0], b[1], b[2], b[3]]) as usize;
    if !(MIN_LEN..=MAX_LEN).contains(&len) {
        return Err(MonitorError::BadLength(len));
    }
    if b.len() < len {
        return Err(MonitorError::Truncated { got: b.len(), want: len });
    }
    let tail = u32::from_be_bytes([b[len - 4], b[len - 3], b[len - 2], b[len - 1]]);
    if tail != TAIL {
        return Err(MonitorError::BadTail(tail));
    }
    let mut r = Reader { b, pos: 4, end: len - 4 };
    let mut p = MonitorPacket {
        timestamp_ms: r.u64(),
        autorun_cycle_mode: r.u8(),
        joints_deg: r.f64s(),
        tcp_pose: r.f64s(),
        user_pose: r.f64s(),
        torque: r.f64s(),
        robot_state: r.i32(),
        servo_ready: r.i32(),
        can_motor_run: r.i32(),
        motor_speed: r.i32s(),
        robot_mode: r.i32(),
        ..Default::default()
    };
    p.analog_input = r.opt(24, |r| r.f64s());
    p.analog_output = r.opt(40, |r| r.f64s());
    p.digital_input = r.opt(8, |r| r.u64());
    p.digital_output = r.opt(8, |r| r.u64());
    p.collision = r.opt(1, |r| r.u8());
    p.flange_pose = r.opt(48, |r| r.f64s());
    p.user_flange_pose = r.opt(48, |r| r.f64s());
    p.emergency_stop = r.opt(1, |r| r.u8());
    p.tcp_speed = r.opt(8, |r| r.f64());
    p.joint_speed_deg_s = r.opt(64, |r| r.f64s());
    p.tcp_acc = r.opt(8, |r| r.f64());
    p.joint_acc = r.opt(64, |r| r.f64s());
    p.joint_temperature = r.opt(48, |r| r.f64s());
    p.joint_torque = r.opt(48, |r| r.f64s());
    p.ext_joint_torque = r.opt(48, |r| r.f64s());
    p.ext_tcp_force_in_tool = r.opt(48, |r| r.f64s());
    p.drag_state = r.opt(1, |r| r.u8());
    Ok(p)
}

/// Encodes a packet of `len` bytes (emulator, tests): fields that do not fit are left out (old
/// firmware), missing optional fields are zero, the rest up to the tail is reserved zeros.
/// `len` is clamped to `MIN_LEN..=MAX_LEN`.
pub fn encode(p: &MonitorPacket, len: usize) -> Vec<u8> {
    let len = len.clamp(MIN_LEN, MAX_LEN);
    let mut b: Vec<u8> = Vec::with_capacity(len);
    b.extend_from_slice(&(len as u32).to_be_bytes());
    b.extend_from_slice(&p.timestamp_ms.to_be_bytes());
    b.push(p.autorun_cycle_mode);
    let f = |b: &mut Vec<u8>, v: &[f64]| v.iter().for_each(|x| b.extend_from_slice(&x.to_be_bytes()));
    f(&mut b, &p.joints_deg);
    f(&mut b, &p.tcp_pose);
    f(&mut b, &p.user_pose);
    f(&mut b, &p.torque);
    for v in [p.robot_state, p.servo_ready, p.can_motor_run] {
        b.extend_from_slice(&v.to_be_bytes());
    }
    p.motor_speed.iter().for_each(|v| b.extend_from_slice(&v.to_be_bytes()));
    b.extend_from_slice(&p.robot_mode.to_be_bytes());
    let mut opt: Vec<u8> = Vec::with_capacity(520);
    f(&mut opt, &p.analog_input.unwrap_or_default());
    f(&mut opt, &p.analog_output.unwrap_or_default());
    opt.extend_from_slice(&p.digital_input.unwrap_or(0).to_be_bytes());
    opt.extend_from_slice(&p.digital_output.unwrap_or(0).to_be_bytes());
    opt.push(p.collision.unwrap_or(0));
    f(&mut opt, &p.flange_pose.unwrap_or_default());
    f(&mut opt, &p.user_flange_pose.unwrap_or_default());
    opt.push(p.emergency_stop.unwrap_or(0));
    f(&mut opt, &[p.tcp_speed.unwrap_or(0.0)]);
    f(&mut opt, &p.joint_speed_deg_s.unwrap_or_default());
    f(&mut opt, &[p.tcp_acc.unwrap_or(0.0)]);
    f(&mut opt, &p.joint_acc.unwrap_or_default());
    f(&mut opt, &p.joint_temperature.unwrap_or_default());
    f(&mut opt, &p.joint_torque.unwrap_or_default());
    f(&mut opt, &p.ext_joint_torque.unwrap_or_default());
    f(&mut opt, &p.ext_tcp_force_in_tool.unwrap_or_default());
    opt.push(p.drag_state.unwrap_or(0));
    let room = len - 4 - b.len();
    b.extend_from_slice(&opt[..opt.len().min(room)]);
    b.resize(len - 4, 0);
    b.extend_from_slice(&TAIL.to_be_bytes());
    b
}

/// Reads one packet from a stream, framed on its length word.
pub async fn read_packet(s: &mut TcpStream, buf: &mut Vec<u8>) -> Result<MonitorPacket, MonitorError> {
    let mut head = [0u8; 4];
    s.read_exact(&mut head).await.map_err(|e| MonitorError::Io(e.to_string()))?;
    let len = u32::from_be_bytes(head) as usize;
    if !(MIN_LEN..=MAX_LEN).contains(&len) {
        return Err(MonitorError::BadLength(len));
    }
    buf.clear();
    buf.extend_from_slice(&head);
    buf.resize(len, 0);
    s.read_exact(&mut buf[4..]).await.map_err(|e| MonitorError::Io(e.to_string()))?;
    decode(buf)
}

/// The latest packet, when it arrived, and the last error.
#[derive(Debug, Default)]
pub struct MonitorShared {
    /// Latest good packet and its arrival time.
    pub latest: Option<(MonitorPacket, Instant)>,
    /// Packets received.
    pub packets: u64,
    /// The last error (garbled packet or connection lost), if any.
    pub error: Option<MonitorError>,
    /// The task ended (connection closed or framing lost).
    pub ended: bool,
}

/// A running monitor client. Dropping it stops the task.
#[derive(Debug)]
pub struct Monitor {
    shared: Arc<Mutex<MonitorShared>>,
    task: tokio::task::JoinHandle<()>,
}

impl Monitor {
    /// Connects to the 8056 port and starts reading packets. A garbled packet ends the task
    /// (the stream cannot be re-framed reliably) and is kept as the error.
    pub async fn connect(addr: &str, timeout: Duration) -> Result<Self, MonitorError> {
        let stream = tokio::time::timeout(timeout, TcpStream::connect(addr))
            .await
            .map_err(|_| MonitorError::Io(format!("connect to {addr} timed out")))?
            .map_err(|e| MonitorError::Io(format!("connect to {addr}: {e}")))?;
        let _ = stream.set_nodelay(true);
        let shared = Arc::new(Mutex::new(MonitorShared::default()));
        let s2 = shared.clone();
        let task = tokio::spawn(async move {
            let mut stream = stream;
            let mut buf = Vec::with_capacity(FULL_LEN);
            loop {
                let r = read_packet(&mut stream, &mut buf).await;
                let Ok(mut g) = s2.lock() else { return };
                match r {
                    Ok(p) => {
                        g.latest = Some((p, Instant::now()));
                        g.packets += 1;
                    }
                    Err(e) => {
                        tracing::warn!("elite monitor: {e}");
                        g.error = Some(e);
                        g.ended = true;
                        return;
                    }
                }
            }
        });
        Ok(Self { shared, task })
    }

    /// The latest packet and its age.
    pub fn latest(&self) -> Option<(MonitorPacket, Duration)> {
        let g = self.shared.lock().ok()?;
        g.latest.as_ref().map(|(p, t)| (p.clone(), t.elapsed()))
    }

    /// Packets received so far.
    pub fn packets(&self) -> u64 {
        self.shared.lock().map(|g| g.packets).unwrap_or(0)
    }

    /// The error that ended the task, if it ended.
    pub fn error(&self) -> Option<MonitorError> {
        self.shared.lock().ok().and_then(|g| g.error.clone())
    }

    /// Whether the task has ended.
    pub fn ended(&self) -> bool {
        self.shared.lock().map(|g| g.ended).unwrap_or(true)
    }
}

impl Drop for Monitor {
    fn drop(&mut self) {
        self.task.abort();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> MonitorPacket {
        MonitorPacket {
            timestamp_ms: 1_765_000_000_123,
            autorun_cycle_mode: 2,
            joints_deg: [10.0, -90.5, 88.25, -80.0, -90.0, 3.0, 0.0, 0.0],
            tcp_pose: [
                -116.42876928044629,
                -445.8173561092616,
                330.01911829033054,
                -2.528732975547022,
                -0.23334446132951653,
                2.9722706513750343,
            ],
            user_pose: [1.0, 2.0, 3.0, 0.1, 0.2, 0.3],
            torque: [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 0.0, 0.0],
            robot_state: 3,
            servo_ready: 1,
            can_motor_run: 1,
            motor_speed: [1, -2, 3, -4, 5, -6, 0, 0],
            robot_mode: 2,
            analog_input: Some([0.5, 1.5, 2.5]),
            analog_output: Some([1.0, 0.0, 0.0, 0.0, 9.5]),
            digital_input: Some(0b1011),
            digital_output: Some(1 << 40),
            collision: Some(0),
            flange_pose: Some([5.0, 6.0, 7.0, 0.5, 0.6, 0.7]),
            user_flange_pose: Some([8.0, 9.0, 10.0, 0.0, 0.0, 0.0]),
            emergency_stop: Some(0),
            tcp_speed: Some(157.0),
            joint_speed_deg_s: Some([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 0.0, 0.0]),
            tcp_acc: Some(246.0),
            joint_acc: Some([0.1; 8]),
            joint_temperature: Some([30.0, 31.0, 32.0, 33.0, 34.0, 35.0]),
            joint_torque: Some([0.0; 6]),
            ext_joint_torque: Some([0.0; 6]),
            ext_tcp_force_in_tool: Some([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
            drag_state: Some(0),
        }
    }

    #[test]
    fn full_packet_round_trip() {
        let p = sample();
        let b = encode(&p, FULL_LEN);
        assert_eq!(b.len(), 1024);
        assert_eq!(&b[1020..], &[0xEC, 0x80, 0x56, 0xEC]);
        assert_eq!(decode(&b).unwrap(), p);
    }

    #[test]
    fn documented_offsets() {
        // robotState at 237 and machinePose at 77 (the vendor's own C# example); tail at 1020.
        let b = encode(&sample(), FULL_LEN);
        assert_eq!(i32::from_be_bytes(b[237..241].try_into().unwrap()), 3);
        assert_eq!(f64::from_be_bytes(b[77..85].try_into().unwrap()), -116.42876928044629);
        assert_eq!(i32::from_be_bytes(b[281..285].try_into().unwrap()), 2); // robotMode
        assert_eq!(b[365], 0); // collision
        assert_eq!(f64::from_be_bytes(b[463..471].try_into().unwrap()), 157.0); // tcpSpeed
        assert_eq!(f64::from_be_bytes(b[607..615].try_into().unwrap()), 30.0); // jointTemperature[0]
        // Hand-built: only these bytes set, the rest zero.
        let mut h = vec![0u8; 1024];
        h[0..4].copy_from_slice(&1024u32.to_be_bytes());
        h[13..21].copy_from_slice(&45.5f64.to_be_bytes());
        h[237..241].copy_from_slice(&5i32.to_be_bytes());
        h[462] = 1;
        h[1020..].copy_from_slice(&TAIL.to_be_bytes());
        let p = decode(&h).unwrap();
        assert_eq!(p.joints_deg[0], 45.5);
        assert_eq!(p.robot_state, 5);
        assert_eq!(p.emergency_stop, Some(1));
    }

    #[test]
    fn short_old_firmware_packet() {
        let p = sample();
        // Ends after jointAcc (offset 607) + tail.
        let b = encode(&p, 611);
        let d = decode(&b).unwrap();
        assert_eq!(d.joints_deg, p.joints_deg);
        assert_eq!(d.joint_acc, p.joint_acc);
        assert_eq!(d.joint_temperature, None);
        assert_eq!(d.drag_state, None);
        // The shortest accepted packet has no optional fields at all.
        let d = decode(&encode(&p, MIN_LEN)).unwrap();
        assert_eq!(d.robot_mode, 2);
        assert_eq!(d.analog_input, None);
    }

    #[test]
    fn garbled_packets_are_errors() {
        let mut b = encode(&sample(), FULL_LEN);
        b[1023] ^= 0xFF;
        assert!(matches!(decode(&b), Err(MonitorError::BadTail(_))));
        let b = encode(&sample(), FULL_LEN);
        assert!(matches!(decode(&b[..500]), Err(MonitorError::Truncated { .. })));
        assert!(matches!(decode(&[0, 0, 0, 3]), Err(MonitorError::BadLength(3))));
        assert!(matches!(decode(&[0xFF; 8]), Err(MonitorError::BadLength(_))));
        assert!(decode(&[]).is_err());
    }
}
