//! Who may talk to the lab: the `Host` of every request and the `Origin` of every WebSocket
//! upgrade must name this server, on any bound address (against DNS rebinding, where a
//! foreign name resolves to the lab's address and the browser sends that name).
//!
//! The names allowed come from the bound address: an IP literal (which rebinding cannot
//! forge: it needs a name) with the bound port, the address itself or, bound to loopback,
//! any loopback address, or, bound to all interfaces (`0.0.0.0`, `::`), any IP literal;
//! `localhost` when bound to loopback or all interfaces; and each name the user allows
//! (`--allow-origin`).

use axum::http::{header, HeaderMap};
use std::net::{IpAddr, SocketAddr};

/// The names (`host:port`, lower case) this server answers to.
#[derive(Debug, Clone)]
pub struct Access {
    addr: SocketAddr,
    /// Extra `host:port` names the user allowed.
    extra: Vec<String>,
}

impl Access {
    /// The names of a server bound to `addr`, plus `allow`: each an origin
    /// `http://HOST[:PORT]` or a `HOST[:PORT]` (the port defaults to the bound one).
    pub fn new(addr: SocketAddr, allow: &[String]) -> Result<Access, String> {
        let extra = allow
            .iter()
            .map(|a| normalise(a, addr.port()))
            .collect::<Result<_, _>>()?;
        Ok(Access { addr, extra })
    }

    /// Whether `host` (a `Host` header's value) names this server.
    pub fn host_allowed(&self, host: &str) -> bool {
        let host = host.to_ascii_lowercase();
        let Some((name, port)) = split_host_port(&host) else {
            return false;
        };
        if self.extra.iter().any(|e| *e == format!("{name}:{port}")) {
            return true;
        }
        if port != self.addr.port() {
            return false;
        }
        let bound = self.addr.ip();
        match name
            .trim_start_matches('[')
            .trim_end_matches(']')
            .parse::<IpAddr>()
        {
            Ok(ip) => {
                bound.is_unspecified() || ip == bound || (bound.is_loopback() && ip.is_loopback())
            }
            Err(_) => name == "localhost" && (bound.is_loopback() || bound.is_unspecified()),
        }
    }

    /// Whether a request's `Host` names this server (a request without one, from an
    /// HTTP/1.0 client, is served: a browser always sends `Host`).
    pub fn request_allowed(&self, headers: &HeaderMap) -> bool {
        match headers.get(header::HOST) {
            None => true,
            Some(h) => h.to_str().is_ok_and(|h| self.host_allowed(h)),
        }
    }

    /// Whether a WebSocket upgrade's `Origin` may connect: none (not a browser), or
    /// `http://` and a name of this server.
    pub fn origin_allowed(&self, headers: &HeaderMap) -> bool {
        let Some(origin) = headers.get(header::ORIGIN) else {
            return true;
        };
        origin
            .to_str()
            .ok()
            .and_then(|o| o.strip_prefix("http://"))
            .is_some_and(|rest| self.host_allowed(rest))
    }
}

/// `HOST:PORT` → `(HOST, PORT)`; a bare `HOST` is port 80 (a browser leaves it out).
fn split_host_port(host: &str) -> Option<(&str, u16)> {
    let (name, port) = match host.rfind(':') {
        // `[::1]:80`, `a:80`; but `::1` alone (no brackets) is not a Host.
        Some(i) if !host[..i].contains(':') || host[..i].ends_with(']') => {
            (&host[..i], host[i + 1..].parse().ok()?)
        }
        Some(_) => return None,
        None => (host, 80),
    };
    (!name.is_empty()).then_some((name, port))
}

/// An `--allow-origin` value as `host:port`, lower case.
fn normalise(value: &str, bound_port: u16) -> Result<String, String> {
    let v = value.trim().to_ascii_lowercase();
    let v = v.strip_prefix("http://").unwrap_or(&v);
    let v = v.strip_suffix('/').unwrap_or(v);
    let bad = v.is_empty() || v.contains(['/', '@', ' ', '?', '#']) || v.starts_with("https:");
    if bad {
        return Err(format!(
            "--allow-origin {value}: give a name as HOST, HOST:PORT or http://HOST:PORT"
        ));
    }
    let has_port = v
        .rfind(':')
        .is_some_and(|i| !v[..i].contains(':') || v[..i].ends_with(']'));
    let v = if has_port {
        v.to_string()
    } else {
        format!("{v}:{bound_port}")
    };
    match split_host_port(&v) {
        Some((name, port)) => Ok(format!("{name}:{port}")),
        None => Err(format!(
            "--allow-origin {value}: the port is not a number from 0 to 65535"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn headers(pairs: &[(header::HeaderName, &str)]) -> HeaderMap {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.insert(k.clone(), v.parse().expect("a header value"));
        }
        h
    }

    fn origin_ok(a: &Access, o: &str) -> bool {
        a.origin_allowed(&headers(&[(header::ORIGIN, o)]))
    }

    #[test]
    fn loopback_accepts_only_its_own_origins_and_hosts() {
        let a = Access::new(([127, 0, 0, 1], 4000).into(), &[]).expect("no extra names");
        for o in [
            "http://127.0.0.1:4000",
            "http://localhost:4000",
            "http://[::1]:4000",
        ] {
            assert!(origin_ok(&a, o), "{o}");
        }
        for o in [
            "http://127.0.0.1:4001",
            "http://evil.example",
            "https://127.0.0.1:4000",
            "http://127.0.0.1:4000.evil.example",
            "null",
        ] {
            assert!(!origin_ok(&a, o), "{o}");
        }
        assert!(
            a.origin_allowed(&HeaderMap::new()),
            "no Origin: not a browser"
        );
        assert!(a.host_allowed("localhost:4000"));
        assert!(!a.host_allowed("evil.example:4000"));
    }

    /// Issue 20, item 3: bound elsewhere (all interfaces, or one address), a foreign name is
    /// refused as Host and as Origin unless the user allowed it; IP literals are served.
    #[test]
    fn another_host_checks_host_and_origin_too() {
        for bound in [[0, 0, 0, 0], [192, 0, 2, 7]] {
            let addr: SocketAddr = (bound, 4000).into();
            let a = Access::new(addr, &[]).expect("no extra names");
            assert!(a.host_allowed("192.0.2.7:4000"));
            assert!(origin_ok(&a, "http://192.0.2.7:4000"));
            assert!(!a.host_allowed("evil.example:4000"), "{addr}");
            assert!(!origin_ok(&a, "http://evil.example:4000"), "{addr}");
            assert!(!a.host_allowed("lab.example:4000"));
            let a = Access::new(addr, &["lab.example".into()]).expect("a name");
            assert!(a.host_allowed("lab.example:4000"));
            assert!(a.host_allowed("LAB.example:4000"));
            assert!(origin_ok(&a, "http://lab.example:4000"));
            assert!(!a.host_allowed("lab.example:4001"));
            assert!(!a.host_allowed("evil.example:4000"));
        }
        // One address bound: another IP is not this server.
        let a = Access::new(([192, 0, 2, 7], 4000).into(), &[]).expect("no extra names");
        assert!(!a.host_allowed("192.0.2.8:4000"));
        assert!(!a.host_allowed("localhost:4000"));
    }

    #[test]
    fn allowed_names_take_three_spellings_and_refuse_others() {
        let addr: SocketAddr = ([0, 0, 0, 0], 8765).into();
        for v in [
            "lab.example",
            "lab.example:8765",
            "http://lab.example:8765/",
        ] {
            let a = Access::new(addr, &[v.into()]).expect(v);
            assert!(a.host_allowed("lab.example:8765"), "{v}");
        }
        let a = Access::new(addr, &["lab.example:80".into()]).expect("port 80");
        assert!(
            a.host_allowed("lab.example"),
            "port 80 is left out by browsers"
        );
        for v in [
            "",
            "https://lab.example",
            "lab.example/path",
            "lab.example:99999",
            "u@lab",
        ] {
            assert!(Access::new(addr, &[v.into()]).is_err(), "{v:?}");
        }
    }
}
