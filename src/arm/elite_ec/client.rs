//! The 8055 JSON-RPC connection: one request in flight, id matching, a timeout on every call,
//! and the no-reply sends of transparent transmission.
//!
//! A reader task turns the socket into lines; it notices a closed connection at once (also
//! while nothing is awaited, e.g. when streamed points get no replies), so the next call or
//! streamed point fails within one control tick.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use serde_json::Value;
use tokio::io::{AsyncBufReadExt, AsyncReadExt, AsyncWriteExt, BufReader};
use tokio::net::TcpStream;
use tokio::net::tcp::OwnedWriteHalf;
use tokio::sync::mpsc;
use tokio::task::JoinHandle;

use super::rpc::{self, RpcError};
use crate::arm::ArmError;

/// Longest reply line accepted, bytes.
const MAX_LINE: u64 = 1 << 20;

/// A connected JSON-RPC client.
#[derive(Debug)]
pub struct RpcConn {
    writer: OwnedWriteHalf,
    lines: mpsc::UnboundedReceiver<Result<String, String>>,
    alive: Arc<AtomicBool>,
    next_id: u64,
    timeout: Duration,
    reader: JoinHandle<()>,
}

impl Drop for RpcConn {
    fn drop(&mut self) {
        self.reader.abort();
    }
}

impl RpcConn {
    /// Connects to `addr` (host:port) within `timeout`; every later call also times out after it.
    pub async fn connect(addr: &str, timeout: Duration) -> Result<Self, ArmError> {
        let sock = tokio::time::timeout(timeout, TcpStream::connect(addr))
            .await
            .map_err(|_| ArmError::Timeout {
                call: format!("connect {addr}"),
                timeout_ms: timeout.as_millis() as u64,
            })?
            .map_err(|e| ArmError::Connection(format!("{addr}: {e}")))?;
        let _ = sock.set_nodelay(true);
        let (rd, writer) = sock.into_split();
        let (tx, lines) = mpsc::unbounded_channel();
        let alive = Arc::new(AtomicBool::new(true));
        let alive2 = alive.clone();
        let reader = tokio::spawn(async move {
            let mut rd = BufReader::new(rd);
            let mut buf = Vec::new();
            loop {
                buf.clear();
                let r = (&mut rd).take(MAX_LINE).read_until(b'\n', &mut buf).await;
                let msg = match r {
                    Ok(0) => Err("connection closed by the controller".to_string()),
                    Ok(_) if !buf.ends_with(b"\n") && buf.len() as u64 >= MAX_LINE => {
                        Err(format!("reply line longer than {MAX_LINE} bytes"))
                    }
                    Ok(_) => Ok(String::from_utf8_lossy(&buf).into_owned()),
                    Err(e) => Err(e.to_string()),
                };
                let end = msg.is_err();
                if end {
                    alive2.store(false, Ordering::SeqCst);
                }
                if tx.send(msg).is_err() || end {
                    return;
                }
            }
        });
        Ok(Self { writer, lines, alive, next_id: 1, timeout, reader })
    }

    /// Whether the connection is still open: the reader has not seen it end, and the kernel
    /// has no end-of-stream waiting (a non-blocking peek, so a close is seen even before the
    /// reader task has run).
    pub fn alive(&self) -> bool {
        if !self.alive.load(Ordering::SeqCst) {
            return false;
        }
        if self.peer_closed() {
            self.alive.store(false, Ordering::SeqCst);
            return false;
        }
        true
    }

    fn peer_closed(&self) -> bool {
        #[cfg(unix)]
        {
            let sock = socket2::SockRef::from(self.writer.as_ref());
            let mut b = [std::mem::MaybeUninit::<u8>::uninit(); 1];
            match sock.peek(&mut b) {
                Ok(0) => true,
                Ok(_) => false,
                Err(e) => {
                    e.kind() != std::io::ErrorKind::WouldBlock && e.kind() != std::io::ErrorKind::Interrupted
                }
            }
        }
        #[cfg(not(unix))]
        {
            false
        }
    }

    /// The per-call timeout.
    pub fn timeout(&self) -> Duration {
        self.timeout
    }

    async fn write(&mut self, method: &str, line: &str) -> Result<(), ArmError> {
        if !self.alive() {
            return Err(ArmError::Connection("control connection lost".into()));
        }
        match tokio::time::timeout(self.timeout, self.writer.write_all(line.as_bytes())).await {
            Err(_) => {
                Err(ArmError::Timeout { call: method.into(), timeout_ms: self.timeout.as_millis() as u64 })
            }
            Ok(Err(e)) => {
                self.alive.store(false, Ordering::SeqCst);
                Err(ArmError::Connection(format!("sending {method}: {e}")))
            }
            Ok(Ok(())) => Ok(()),
        }
    }

    /// Calls `method` and waits for its reply (decoded result), within the timeout.
    pub async fn call(&mut self, method: &str, params: Option<Value>) -> Result<Value, ArmError> {
        self.call_with_timeout(method, params, self.timeout).await
    }

    /// Like [`RpcConn::call`] with its own timeout.
    pub async fn call_with_timeout(
        &mut self,
        method: &str,
        params: Option<Value>,
        timeout: Duration,
    ) -> Result<Value, ArmError> {
        // Late replies of calls that timed out are dropped here.
        while let Ok(m) = self.lines.try_recv() {
            if let Err(e) = m {
                return Err(ArmError::Connection(e));
            }
        }
        let id = self.next_id;
        self.next_id += 1;
        let line = rpc::encode_request(id, method, params.as_ref());
        self.write(method, &line).await?;
        let deadline = tokio::time::Instant::now() + timeout;
        loop {
            let msg = match tokio::time::timeout_at(deadline, self.lines.recv()).await {
                Err(_) => {
                    return Err(ArmError::Timeout {
                        call: method.into(),
                        timeout_ms: timeout.as_millis() as u64,
                    });
                }
                Ok(None) => return Err(ArmError::Connection("control connection lost".into())),
                Ok(Some(Err(e))) => return Err(ArmError::Connection(e)),
                Ok(Some(Ok(line))) => line,
            };
            if msg.trim().is_empty() {
                continue;
            }
            let reply = rpc::parse_reply(&msg).map_err(|e| ArmError::Protocol(format!("{method}: {e}")))?;
            match reply.id {
                Some(rid) if rid < id => continue, // a late reply to an earlier call
                Some(rid) if rid > id => {
                    return Err(ArmError::Protocol(format!("{method}: reply id {rid}, expected {id}")));
                }
                _ => {}
            }
            return reply.outcome.map_err(|e| match e {
                RpcError::Controller { message } => ArmError::Refused { call: method.into(), message },
                other => ArmError::Protocol(format!("{method}: {other}")),
            });
        }
    }

    /// Sends a request the controller does not answer (transparent transmission with
    /// `response_enable` 0); fails only if the connection is gone.
    pub async fn send_no_reply(&mut self, method: &str, params: Option<Value>) -> Result<(), ArmError> {
        if let Ok(Err(e)) = self.lines.try_recv() {
            return Err(ArmError::Connection(e));
        }
        let id = self.next_id;
        self.next_id += 1;
        let line = rpc::encode_request(id, method, params.as_ref());
        self.write(method, &line).await
    }
}

/// Helpers to read typed results.
pub(crate) fn as_i64(call: &str, v: &Value) -> Result<i64, ArmError> {
    v.as_i64()
        .or_else(|| v.as_f64().map(|f| f as i64))
        .or_else(|| v.as_bool().map(i64::from))
        .ok_or_else(|| ArmError::Protocol(format!("{call}: expected an integer, got {v}")))
}

pub(crate) fn as_bool(call: &str, v: &Value) -> Result<bool, ArmError> {
    v.as_bool()
        .or_else(|| v.as_i64().map(|i| i != 0))
        .ok_or_else(|| ArmError::Protocol(format!("{call}: expected a boolean, got {v}")))
}

pub(crate) fn as_f64s(call: &str, v: &Value, min_len: usize) -> Result<Vec<f64>, ArmError> {
    let a = v.as_array().ok_or_else(|| ArmError::Protocol(format!("{call}: expected an array, got {v}")))?;
    let out: Option<Vec<f64>> = a.iter().map(|x| x.as_f64().filter(|f| f.is_finite())).collect();
    match out {
        Some(o) if o.len() >= min_len => Ok(o),
        _ => Err(ArmError::Protocol(format!("{call}: expected at least {min_len} numbers, got {v}"))),
    }
}
