//! The 8055 JSON-RPC line codec, both sides.
//!
//! A request is one JSON object on one line, terminated by `\n`, keys in the order of the vendor's
//! examples: `{"jsonrpc":"2.0","method":"getRobotMode","id":1}` (no `params` when there are
//! none). The reply's `result` is itself a JSON document encoded as a string (`"2"`, `"true"`,
//! `"[1.0,2.0]"`), so it is decoded twice; an `error` object carries a `message`.

use serde_json::Value;

/// Errors of the codec.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RpcError {
    /// Not JSON, or not a JSON-RPC reply/request.
    #[error("malformed JSON-RPC message ({reason}): {line}")]
    Malformed {
        /// What is wrong.
        reason: String,
        /// The offending line (cut to 200 characters).
        line: String,
    },
    /// The controller answered with an error object.
    #[error("{message}")]
    Controller {
        /// `error.message`.
        message: String,
    },
}

fn malformed(reason: impl Into<String>, line: &str) -> RpcError {
    RpcError::Malformed { reason: reason.into(), line: line.chars().take(200).collect() }
}

/// A JSON number that prints as an integer when it is one (`40`, not `40.0`), like the Python SDK.
pub fn num(v: f64) -> Value {
    if v.is_finite() && v.fract() == 0.0 && v.abs() < 1e15 { Value::from(v as i64) } else { Value::from(v) }
}

/// One request line, `\n`-terminated.
pub fn encode_request(id: u64, method: &str, params: Option<&Value>) -> String {
    let method = Value::from(method);
    match params {
        Some(p) => format!("{{\"jsonrpc\":\"2.0\",\"method\":{method},\"params\":{p},\"id\":{id}}}\n"),
        None => format!("{{\"jsonrpc\":\"2.0\",\"method\":{method},\"id\":{id}}}\n"),
    }
}

/// A parsed reply.
#[derive(Debug, Clone, PartialEq)]
pub struct Reply {
    /// The request id it answers (`None` when the controller sent `null` or none).
    pub id: Option<u64>,
    /// The decoded result, or the controller's error.
    pub outcome: Result<Value, RpcError>,
}

/// Parses one reply line; the result string is decoded a second time. A result that is not a
/// string (not seen from real controllers) is taken as it is.
pub fn parse_reply(line: &str) -> Result<Reply, RpcError> {
    let v: Value = serde_json::from_str(line.trim()).map_err(|e| malformed(e.to_string(), line))?;
    let obj = v.as_object().ok_or_else(|| malformed("not an object", line))?;
    let id = match obj.get("id") {
        None | Some(Value::Null) => None,
        Some(Value::Number(n)) => {
            Some(n.as_u64().ok_or_else(|| malformed("id is not a non-negative integer", line))?)
        }
        Some(Value::String(s)) => Some(s.parse().map_err(|_| malformed("id is not an integer", line))?),
        Some(_) => return Err(malformed("id is not a number", line)),
    };
    if let Some(err) = obj.get("error") {
        let message =
            err.get("message").and_then(Value::as_str).map(str::to_string).unwrap_or_else(|| err.to_string());
        return Ok(Reply { id, outcome: Err(RpcError::Controller { message }) });
    }
    let result = obj.get("result").ok_or_else(|| malformed("neither result nor error", line))?;
    let outcome = match result {
        Value::String(s) => {
            serde_json::from_str(s).map_err(|e| malformed(format!("result string is not JSON: {e}"), line))
        }
        other => Ok(other.clone()),
    };
    Ok(Reply { id, outcome })
}

/// A parsed request (emulator side).
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// The id as sent (echoed back as it is).
    pub id: Value,
    /// Method name.
    pub method: String,
    /// Params (`{}` when left out; a `[]` from old clients becomes `{}`).
    pub params: Value,
}

/// Parses one request line.
pub fn parse_request(line: &str) -> Result<Request, RpcError> {
    let v: Value = serde_json::from_str(line.trim()).map_err(|e| malformed(e.to_string(), line))?;
    let obj = v.as_object().ok_or_else(|| malformed("not an object", line))?;
    let method =
        obj.get("method").and_then(Value::as_str).ok_or_else(|| malformed("no method", line))?.to_string();
    let id = obj.get("id").cloned().unwrap_or(Value::Null);
    let params = match obj.get("params") {
        None | Some(Value::Null) => Value::Object(Default::default()),
        Some(Value::Array(a)) if a.is_empty() => Value::Object(Default::default()),
        Some(p) => p.clone(),
    };
    Ok(Request { id, method, params })
}

/// A reply line with the result encoded as a JSON string, `\n`-terminated.
pub fn encode_result(id: &Value, result: &Value) -> String {
    let inner = Value::from(result.to_string());
    format!("{{\"jsonrpc\":\"2.0\",\"result\":{inner},\"id\":{id}}}\n")
}

/// An error reply line, `\n`-terminated.
pub fn encode_error(id: &Value, code: i64, message: &str) -> String {
    let message = Value::from(message);
    format!("{{\"jsonrpc\":\"2.0\",\"error\":{{\"code\":{code},\"message\":{message}}},\"id\":{id}}}\n")
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn request_lines_like_the_vendor_examples() {
        // The official examples (docs.elibot.cn, 8055 usage page).
        assert_eq!(
            encode_request(1, "clearAlarm", None),
            "{\"jsonrpc\":\"2.0\",\"method\":\"clearAlarm\",\"id\":1}\n"
        );
        assert_eq!(
            encode_request(1, "getRobotMode", None),
            "{\"jsonrpc\":\"2.0\",\"method\":\"getRobotMode\",\"id\":1}\n"
        );
        let p = json!({"status": 1});
        assert_eq!(
            encode_request(7, "set_servo_status", Some(&p)),
            "{\"jsonrpc\":\"2.0\",\"method\":\"set_servo_status\",\"params\":{\"status\":1},\"id\":7}\n"
        );
    }

    #[test]
    fn integers_print_as_integers() {
        assert_eq!(num(40.0).to_string(), "40");
        assert_eq!(num(0.1).to_string(), "0.1");
        assert_eq!(num(-90.0).to_string(), "-90");
    }

    #[test]
    fn result_is_decoded_twice() {
        let r = parse_reply("{\"jsonrpc\":\"2.0\",\"result\":\"2\",\"id\":1}").unwrap();
        assert_eq!(r.id, Some(1));
        assert_eq!(r.outcome, Ok(json!(2)));
        let r = parse_reply("{\"jsonrpc\":\"2.0\",\"result\":\"[1.5,-2]\",\"id\":3}\n").unwrap();
        assert_eq!(r.outcome, Ok(json!([1.5, -2])));
        let r = parse_reply("{\"jsonrpc\":\"2.0\",\"result\":\"true\",\"id\":3}").unwrap();
        assert_eq!(r.outcome, Ok(json!(true)));
    }

    #[test]
    fn error_message_is_typed() {
        let r = parse_reply(
            "{\"jsonrpc\":\"2.0\",\"error\":{\"code\":-32601,\"message\":\"Method not found\"},\"id\":5}",
        )
        .unwrap();
        assert_eq!(r.outcome, Err(RpcError::Controller { message: "Method not found".into() }));
    }

    #[test]
    fn malformed_is_an_error_not_a_panic() {
        for bad in [
            "",
            "{",
            "[]",
            "{\"jsonrpc\":\"2.0\",\"id\":1}",
            "\u{0}\u{1}garbage",
            "{\"result\":\"{bad\",\"id\":1}",
        ] {
            let r = parse_reply(bad);
            let is_err = r.is_err() || r.as_ref().map(|r| r.outcome.is_err()).unwrap_or(false);
            assert!(is_err, "{bad:?} → {r:?}");
        }
        assert!(parse_request("nonsense").is_err());
    }

    #[test]
    fn emulator_side_round_trip() {
        let line = encode_request(9, "get_joint_pos", None);
        let req = parse_request(&line).unwrap();
        assert_eq!(req.method, "get_joint_pos");
        let reply = encode_result(&req.id, &json!([0.0, -90.0]));
        assert_eq!(reply, "{\"jsonrpc\":\"2.0\",\"result\":\"[0.0,-90.0]\",\"id\":9}\n");
        let r = parse_reply(&reply).unwrap();
        assert_eq!((r.id, r.outcome), (Some(9), Ok(json!([0.0, -90.0]))));
        // Old clients send "params":[].
        let req = parse_request("{\"method\":\"stop\",\"params\":[],\"jsonrpc\":\"2.0\",\"id\":1}").unwrap();
        assert_eq!(req.params, json!({}));
    }
}
