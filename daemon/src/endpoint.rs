//! `--gcs` / `--board` endpoint strings (NOTES §3).

use std::fmt;
use std::net::SocketAddr;

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Endpoint {
    /// Send to a fixed address from an ephemeral port (SITL style); answers come back to us.
    UdpOut(String),
    /// Bind and serve every peer that sends to us.
    UdpIn(SocketAddr),
    TcpIn(SocketAddr),
    TcpOut(String),
    Serial { path: String, baud: u32 },
}

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("endpoint `{text}`: {reason}")]
pub struct EndpointError {
    pub text: String,
    pub reason: String,
}

fn host_port(text: &str, rest: &str) -> Result<String, EndpointError> {
    let err = |r: &str| EndpointError { text: text.into(), reason: r.into() };
    let (host, port) = rest.rsplit_once(':').ok_or_else(|| err("expected HOST:PORT"))?;
    if host.is_empty() {
        return Err(err("empty host"));
    }
    port.parse::<u16>().map_err(|_| err("port is not a number 0..65535"))?;
    Ok(rest.to_string())
}

impl Endpoint {
    pub fn parse(text: &str) -> Result<Endpoint, EndpointError> {
        let err = |r: &str| EndpointError { text: text.into(), reason: r.into() };
        let (kind, rest) = text.split_once(':').ok_or_else(|| err("expected KIND:ADDRESS (udpout, udpin, tcpin, tcpout, serial)"))?;
        match kind {
            "udpout" | "udp" => Ok(Endpoint::UdpOut(host_port(text, rest)?)),
            "tcpout" | "tcp" => Ok(Endpoint::TcpOut(host_port(text, rest)?)),
            "udpin" => Ok(Endpoint::UdpIn(rest.parse().map_err(|_| err("expected ADDR:PORT, e.g. 0.0.0.0:14550"))?)),
            "tcpin" => Ok(Endpoint::TcpIn(rest.parse().map_err(|_| err("expected ADDR:PORT, e.g. 0.0.0.0:5760"))?)),
            "serial" => {
                let (path, baud) = rest.rsplit_once(':').ok_or_else(|| err("expected serial:PATH:BAUD"))?;
                let baud: u32 = baud.parse().map_err(|_| err("baud rate is not a number"))?;
                if path.is_empty() || baud == 0 {
                    return Err(err("expected serial:PATH:BAUD"));
                }
                Ok(Endpoint::Serial { path: path.into(), baud })
            }
            _ => Err(err("unknown kind (udpout, udpin, tcpin, tcpout, serial)")),
        }
    }
}

impl fmt::Display for Endpoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Endpoint::UdpOut(a) => write!(f, "udpout:{a}"),
            Endpoint::UdpIn(a) => write!(f, "udpin:{a}"),
            Endpoint::TcpIn(a) => write!(f, "tcpin:{a}"),
            Endpoint::TcpOut(a) => write!(f, "tcpout:{a}"),
            Endpoint::Serial { path, baud } => write!(f, "serial:{path}:{baud}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_kind_and_rejects_bad_ones() {
        assert_eq!(Endpoint::parse("udpout:127.0.0.1:14550"), Ok(Endpoint::UdpOut("127.0.0.1:14550".into())));
        assert_eq!(Endpoint::parse("udpin:0.0.0.0:14551"), Ok(Endpoint::UdpIn("0.0.0.0:14551".parse().unwrap())));
        assert_eq!(Endpoint::parse("tcpin:127.0.0.1:5760"), Ok(Endpoint::TcpIn("127.0.0.1:5760".parse().unwrap())));
        assert_eq!(Endpoint::parse("tcpout:localhost:5760"), Ok(Endpoint::TcpOut("localhost:5760".into())));
        assert_eq!(Endpoint::parse("serial:/dev/ttyUSB0:57600"), Ok(Endpoint::Serial { path: "/dev/ttyUSB0".into(), baud: 57600 }));
        for bad in ["udpout", "udpout:host", "udpout:h:99999", "udpin:nothost:1", "carrier:pigeon", "serial:/dev/x:fast", "tcpout::5"] {
            assert!(Endpoint::parse(bad).is_err(), "{bad}");
        }
        assert_eq!(Endpoint::parse("tcpin:127.0.0.1:5760").unwrap().to_string(), "tcpin:127.0.0.1:5760");
    }
}
