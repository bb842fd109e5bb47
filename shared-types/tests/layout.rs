//! The layout descriptions are complete and exact: an outside reader can decode with them.

use shared_types::bus::raw::all_topics;
use shared_types::layout::{FieldType, TypeLayout, decode};
use shared_types::*;

/// Walks a layout and checks fields tile the struct exactly, in order, without overlap.
fn assert_tiles(layout: &TypeLayout) {
    let mut end = 0;
    for field in &layout.fields {
        assert_eq!(
            field.offset, end,
            "{}.{} is not contiguous",
            layout.type_name, field.name
        );
        end = field.offset + field.ty.size();
        if let FieldType::Struct { layout } = &field.ty {
            assert_tiles(layout);
        }
    }
    assert_eq!(
        end, layout.size,
        "{} fields do not fill it",
        layout.type_name
    );
    assert_eq!(layout.size % layout.align, 0);
}

#[test]
fn every_topic_layout_tiles_its_type_and_has_a_react_type_name() {
    let topics = all_topics();
    assert_eq!(topics.len(), 16);
    for topic in topics {
        let layout = (topic.layout)();
        assert!(
            layout.type_name.starts_with("react::"),
            "{}",
            layout.type_name
        );
        assert_tiles(&layout);
    }
}

#[test]
fn sizes_match_the_rust_types() {
    assert_eq!(RovState::layout().size, size_of::<RovState>());
    assert_eq!(TetherPath::layout().size, size_of::<TetherPath>());
    assert_eq!(WaypointList::layout().size, size_of::<WaypointList>());
    assert_eq!(Stamp::layout().size, 32);
}

#[test]
fn a_state_decodes_from_its_layout_alone_to_the_same_values() {
    let mut state = RovState::zeroed();
    state.stamp = Stamp::new(42, 2_100_000_000, 41);
    state.stamp.send_time_ns = 123_456_789;
    state.position = [1.25, -2.5, -1.5];
    state.yaw = -3.0;
    state.velocity = [0.3, 0.0, -0.1];
    state.flags = RovState::FLAG_TETHER_TAUT;
    // Through JSON, as a reader without this crate would get the schema.
    let schema = serde_json::to_string(&RovState::layout()).unwrap();
    let layout: TypeLayout = serde_json::from_str(&schema).unwrap();
    let value = decode(&layout, state.as_bytes()).unwrap();
    assert_eq!(value["stamp"]["seq"], 42);
    assert_eq!(value["stamp"]["cause_seq"], 41);
    assert_eq!(value["stamp"]["send_time_ns"], 123_456_789);
    assert_eq!(value["position"], serde_json::json!([1.25, -2.5, -1.5]));
    assert_eq!(value["yaw"], -3.0);
    assert_eq!(value["flags"], 2);
    assert!(value.get("_pad0").is_none(), "padding is not data");
}

#[test]
fn decoding_rejects_a_buffer_of_the_wrong_size() {
    let state = RovState::zeroed();
    let err = decode(&RovState::layout(), &state.as_bytes()[..100]).unwrap_err();
    assert!(
        err.to_string().contains("expected 128 bytes, got 100"),
        "{err}"
    );
}

#[test]
fn bytes_round_trip_bit_for_bit() {
    let mut event = GraphEvent::zeroed();
    event.node_id = encode_node_id("tether");
    event.exit_status = -9;
    let back = GraphEvent::from_bytes(event.as_bytes()).unwrap();
    assert_eq!(back, event);
    assert_eq!(decode_node_id(&back.node_id), "tether");
    assert!(GraphEvent::from_bytes(&[0u8; 3]).is_none());
}

#[test]
fn node_ids_are_truncated_on_a_character_boundary() {
    let long = "é".repeat(40); // 80 bytes
    let encoded = encode_node_id(&long);
    assert_eq!(decode_node_id(&encoded), "é".repeat(24));
}

#[test]
fn nan_survives_decoding_as_text() {
    let mut state = RovState::zeroed();
    state.yaw = f64::NAN;
    let value = decode(&RovState::layout(), state.as_bytes()).unwrap();
    assert_eq!(value["yaw"], "NaN");
}

#[test]
fn run_ids_are_validated() {
    assert!(Namespace::new("run-1").is_ok());
    for bad in ["", "Run", "a/b", "a_b", &"x".repeat(25)] {
        assert!(Namespace::new(bad).is_err(), "{bad:?} accepted");
    }
    let ns = Namespace::unique();
    assert!(Namespace::new(ns.run_id()).is_ok());
}
