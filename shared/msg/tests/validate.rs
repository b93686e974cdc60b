//! Every decoder gets arbitrary bytes: none panics, every rejection is a typed error, and a
//! sample the check accepts is one every typed reader can decode whole.

use gazeflow_msg::validate::{check_payload, check_sample, Malformed, MAX_IMAGE_SIDE};
use gazeflow_msg::{
    kinds::ALL_KINDS, Detection, DriveCommand, FrameInfo, GazePoint, Header, MessageKind,
    PayloadError, PixelEncoding, FRAME_INFO_LEN, HEADER_LEN,
};

const NOW: u64 = 1_800_000_000_000_000_000;

fn sample(kind: MessageKind, payload: &[u8]) -> Vec<u8> {
    let mut h = Header::new(kind, "cam");
    h.publish_ns = NOW;
    h.capture_ns = NOW;
    h.payload_len = payload.len() as u32;
    let mut out = vec![0u8; HEADER_LEN + payload.len()];
    h.write_to(&mut out);
    out[HEADER_LEN..].copy_from_slice(payload);
    out
}

fn frame(info: FrameInfo, pixels: usize) -> Vec<u8> {
    let mut p = vec![7u8; FRAME_INFO_LEN + pixels];
    info.write_to(&mut p);
    p
}

fn raw_info(width: u32, height: u32, stride: u32, encoding: u32) -> Vec<u8> {
    let mut p = Vec::new();
    for v in [width, height, stride, encoding] {
        p.extend_from_slice(&v.to_le_bytes());
    }
    p
}

/// What a node would do with an accepted payload: decode it whole, touch every byte.
fn decode_whole(kind: MessageKind, payload: &[u8]) {
    match kind {
        MessageKind::Frame | MessageKind::AttentionMap => {
            let info = FrameInfo::read_from(payload).expect("accepted image decodes");
            let pixels = &payload[FRAME_INFO_LEN..info.payload_len()];
            for row in pixels.chunks(info.stride as usize) {
                let n = info.width as usize * info.encoding.bytes_per_pixel();
                assert!(row.len() >= n);
            }
            assert_eq!(info.payload_len(), payload.len());
        }
        MessageKind::GazePoints => {
            let pts = GazePoint::decode_list(payload).expect("accepted list decodes");
            assert!(pts.iter().all(|p| p.x_px.is_finite() && p.y_px.is_finite()));
        }
        MessageKind::Detections => {
            let d = Detection::decode_list(payload).expect("accepted list decodes");
            assert!(d
                .iter()
                .all(|d| d.score.is_finite() && d.width_px.is_finite()));
        }
        MessageKind::DriveCommand => {
            let c = DriveCommand::decode(payload).expect("accepted command decodes");
            assert!(c.steering_rad.is_finite() && c.speed_mps.is_finite());
        }
        MessageKind::Bytes | MessageKind::Tick => {}
    }
}

/// Each property runs on arbitrary inputs for this long (arbtest prints the seed of a failure,
/// so a failing case can be replayed with `.seed(..)`).
const BUDGET_MS: u64 = 400;

#[test]
fn arbitrary_bytes_never_panic() {
    arbtest::arbtest(|u| {
        let bytes: Vec<u8> = u.arbitrary()?;
        for kind in ALL_KINDS {
            let _ = check_sample(&bytes, kind, NOW);
            if check_payload(kind, &bytes).is_ok() {
                decode_whole(kind, &bytes);
            }
            let _ = FrameInfo::read_from(&bytes);
            let _ = GazePoint::decode_list(&bytes);
            let _ = Detection::decode_list(&bytes);
            let _ = DriveCommand::decode(&bytes);
            let _ = Header::read_from(&bytes);
        }
        Ok(())
    })
    .budget_ms(BUDGET_MS)
    .run();
}

#[test]
fn arbitrary_payloads_behind_a_valid_header() {
    arbtest::arbtest(|u| {
        let kind = *u.choose(&ALL_KINDS)?;
        let payload: Vec<u8> = u.arbitrary()?;
        let s = sample(kind, &payload);
        match check_sample(&s, kind, NOW) {
            Ok(h) => decode_whole(kind, &s[HEADER_LEN..HEADER_LEN + h.payload_len as usize]),
            Err(Malformed::Payload { .. }) => {}
            Err(e) => panic!("only the payload can be wrong here: {e}"),
        }
        Ok(())
    })
    .budget_ms(BUDGET_MS)
    .run();
}

#[test]
fn lying_image_geometry_is_rejected() {
    arbtest::arbtest(|u| {
        let (width, height, stride): (u32, u32, u32) = u.arbitrary()?;
        let encoding = u.int_in_range(0u32..=6)?;
        let extra = u.int_in_range(0usize..=63)?;
        let mut p = raw_info(width, height, stride, encoding);
        p.resize(p.len() + extra, 0);
        if check_payload(MessageKind::Frame, &p).is_ok() {
            decode_whole(MessageKind::Frame, &p);
        }
        Ok(())
    })
    .budget_ms(BUDGET_MS)
    .run();
}

#[test]
fn lying_list_counts_are_rejected() {
    arbtest::arbtest(|u| {
        let records = u.int_in_range(0usize..=3)?;
        // Half the time the count is true, so both answers are exercised.
        let count: u32 = if u.arbitrary()? {
            records as u32
        } else {
            u.arbitrary()?
        };
        for (kind, record) in [(MessageKind::GazePoints, 16), (MessageKind::Detections, 24)] {
            let mut p = count.to_le_bytes().to_vec();
            p.extend_from_slice(&[0u8; 4]);
            p.resize(8 + records * record, 0);
            let ok = check_payload(kind, &p).is_ok();
            assert_eq!(
                ok,
                count as usize == records,
                "count {count}, {records} records"
            );
        }
        Ok(())
    })
    .budget_ms(BUDGET_MS)
    .run();
}

#[test]
fn the_issue_cases_are_rejected() {
    let good = frame(
        FrameInfo::packed(848, 480, PixelEncoding::Rgb8),
        848 * 480 * 3,
    );
    assert_eq!(check_payload(MessageKind::Frame, &good), Ok(()));
    // 8 bytes where the layout needs 16.
    assert!(matches!(
        check_payload(MessageKind::Frame, &good[..8]),
        Err(PayloadError::TooShort { needed: 16, .. })
    ));
    // A truncated 848x480 frame.
    assert!(matches!(
        check_payload(MessageKind::Frame, &good[..good.len() - 1]),
        Err(PayloadError::TooShort { .. })
    ));
    // stride < width * bytes_per_pixel.
    let mut p = raw_info(848, 480, 848, 0);
    p.resize(16 + 848 * 480, 0);
    assert!(matches!(
        check_payload(MessageKind::Frame, &p),
        Err(PayloadError::Stride { .. })
    ));
    // stride * height beyond the payload, and sizes that overflow 32- and 64-bit arithmetic.
    for (w, h, s) in [
        (16, 1 << 20, 48),
        (MAX_IMAGE_SIDE, MAX_IMAGE_SIDE, u32::MAX),
        (u32::MAX, u32::MAX, u32::MAX),
    ] {
        let mut p = raw_info(w, h, s, 0);
        p.resize(4096, 0);
        assert!(
            check_payload(MessageKind::Frame, &p).is_err(),
            "{w}x{h} stride {s}"
        );
    }
    // An unknown pixel encoding, and an attention map in rgb8.
    let mut p = raw_info(2, 2, 6, 9);
    p.resize(16 + 12, 0);
    assert_eq!(
        check_payload(MessageKind::Frame, &p),
        Err(PayloadError::Encoding(9))
    );
    let rgb = frame(FrameInfo::packed(2, 2, PixelEncoding::Rgb8), 12);
    assert!(check_payload(MessageKind::AttentionMap, &rgb).is_err());
    // A float map with a NaN.
    let mut map = frame(FrameInfo::packed(2, 1, PixelEncoding::Mono32f), 8);
    map[16..20].copy_from_slice(&1.0f32.to_le_bytes());
    map[20..24].copy_from_slice(&f32::NAN.to_le_bytes());
    assert_eq!(
        check_payload(MessageKind::AttentionMap, &map),
        Err(PayloadError::NotFinite { at: 1 })
    );
    // Gaze with an infinity, a command with a NaN.
    let gaze = GazePoint::encode_list(&[GazePoint {
        x_px: f32::INFINITY,
        y_px: 0.0,
        stamp_ns: 1,
    }]);
    assert!(check_payload(MessageKind::GazePoints, &gaze).is_err());
    let cmd = DriveCommand {
        steering_rad: f32::NAN,
        speed_mps: 1.0,
    }
    .encode();
    assert!(check_payload(MessageKind::DriveCommand, &cmd).is_err());
}

#[test]
fn header_length_and_times_must_be_true() {
    let payload = DriveCommand {
        steering_rad: 0.1,
        speed_mps: 1.0,
    }
    .encode();
    let good = sample(MessageKind::DriveCommand, &payload);
    assert!(check_sample(&good, MessageKind::DriveCommand, NOW).is_ok());
    // payload_len smaller than the sample: the payload would be silently cut.
    let mut short = good.clone();
    short[40..44].copy_from_slice(&4u32.to_le_bytes());
    assert!(matches!(
        check_sample(&short, MessageKind::DriveCommand, NOW),
        Err(Malformed::Length {
            claimed: 4,
            actual: 8
        })
    ));
    // Another type than the input's.
    assert!(matches!(
        check_sample(&good, MessageKind::Frame, NOW),
        Err(Malformed::Kind { .. })
    ));
    assert!(check_sample(&good, MessageKind::Bytes, NOW).is_ok());
    // publish_ns 0, and a time a week ahead.
    for (at, v) in [
        (24, 0u64),
        (24, NOW + 7 * 86_400_000_000_000),
        (16, u64::MAX),
    ] {
        let mut bad = good.clone();
        bad[at..at + 8].copy_from_slice(&v.to_le_bytes());
        assert!(
            matches!(
                check_sample(&bad, MessageKind::DriveCommand, NOW),
                Err(Malformed::Time { .. })
            ),
            "offset {at} value {v}"
        );
    }
}
