//! `react run --live`: the visualisation channels are served over Foxglove's WebSocket
//! protocol while the graph runs.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::time::{Duration, Instant};

use react_e2e::*;

#[test]
fn a_foxglove_client_is_offered_the_scene_metrics_and_transforms_while_the_graph_runs() {
    let port = TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let run = TestGraph::pipe("live", "realtime");
    let child = run.spawn(&["--duration", "6", "--live", &port.to_string()]);
    run.wait_until_up();
    let mut stream = None;
    assert!(
        eventually(Duration::from_secs(10), || {
            stream = TcpStream::connect(("127.0.0.1", port)).ok();
            stream.is_some()
        }),
        "nothing listens on {port}"
    );
    let mut stream = stream.unwrap();
    write!(
        stream,
        "GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
         Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\
         Sec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n"
    )
    .unwrap();
    stream
        .set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    // The handshake's answer, then the server's text frames: serverInfo and advertise.
    let mut received = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(5);
    let wanted = [
        "/viz/scene",
        "/viz/metrics",
        "/viz/transforms",
        "foxglove.SceneUpdate",
    ];
    while Instant::now() < deadline {
        let mut buf = [0u8; 65536];
        if let Ok(n) = stream.read(&mut buf) {
            received.extend_from_slice(&buf[..n]);
        }
        let text = String::from_utf8_lossy(&received);
        if wanted.iter().all(|w| text.contains(w)) {
            break;
        }
    }
    let text = String::from_utf8_lossy(&received);
    assert!(text.starts_with("HTTP/1.1 101"), "{text}");
    assert!(text.contains("foxglove.sdk.v1"), "{text}");
    for w in wanted {
        assert!(text.contains(w), "{w} not advertised: {text}");
    }
    drop(stream);
    let out = wait_with_limit(child, Duration::from_secs(60));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The same channels are in the recording.
    let rec = Recording::read(&run.record);
    assert!(rec.count("/viz/scene") > 10);
    assert!(rec.count("/viz/metrics") > 10);
}
