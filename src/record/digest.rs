//! The recording's digest. RRF2 checksums only its footer, so a flip inside a chunk's data that
//! decodes to another valid value (a float, a colour, a time) would pass any reader. The
//! recorder therefore ends the file with one more chunk: the SHA-256 of every byte before it.
//! `inspect` recomputes the hash and rebuilds the frame the recorder writes for it: the file's
//! last chunk must be that frame byte for byte, and the footer after it has rerun's xxh32, so
//! no byte of the file is left unchecked.
//!
//! The chunk lives in the blueprint store (the file's layout, not the mission's data): two runs
//! of the same plan record equal data with different rerun ids, hence different digests, and
//! `rerun rrd compare` compares only the recording stores.

use std::cell::RefCell;
use std::rc::Rc;

use re_log_encoding::{Encoder, EncodingOptions};
use rerun::archetypes::TextDocument;
use rerun::external::re_build_info::CrateVersion;
use rerun::log::{Chunk, ChunkError, ChunkId, LogMsg, RowId};
use rerun::{StoreId, TimePoint};
use sha2::{Digest as _, Sha256};

/// The blueprint entity that holds the digest.
pub const ENTITY: &str = "covert_twin/integrity";
const PREFIX: &str = "SHA-256 of this recording's bytes before this chunk, checked by `covert-twin inspect`: ";

pub type Sha = [u8; 32];

pub fn sha256(bytes: &[u8]) -> Sha {
    Sha256::digest(bytes).into()
}

pub fn hex(sha: &Sha) -> String {
    sha.iter().map(|b| format!("{b:02x}")).collect()
}

/// Encodes the messages as one RRD stream ending with the digest chunk, in their blueprint's
/// store: the messages are encoded once, the bytes so far hashed, then the digest chunk and
/// the footer (whose manifest lists it) appended by the same encoder.
pub fn seal(msgs: &[LogMsg]) -> Result<Vec<u8>, String> {
    let blueprint = msgs
        .iter()
        .find_map(|m| match m {
            LogMsg::SetStoreInfo(info) if info.info.store_id.kind() == rerun::StoreKind::Blueprint => {
                Some(&info.info.store_id)
            }
            _ => None,
        })
        .ok_or("the recording has no blueprint store to hold its digest")?;
    let e = |e: re_log_encoding::EncodeError| format!("encoding the recording: {e}");
    let out = Shared::default();
    let mut encoder =
        Encoder::new_eager(CrateVersion::LOCAL, EncodingOptions::PROTOBUF_COMPRESSED, out.clone()).map_err(e)?;
    encoder.extend(msgs.iter().map(Ok::<_, ChunkError>)).map_err(e)?;
    let sha = sha256(&out.0.borrow());
    encoder.append(&message(blueprint, &sha)?).map_err(e)?;
    encoder.finish().map_err(e)?;
    drop(encoder);
    Ok(out.0.take())
}

/// The encoder's output, readable while the encoder still holds it.
#[derive(Clone, Default)]
struct Shared(Rc<RefCell<Vec<u8>>>);

impl std::io::Write for Shared {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.borrow_mut().extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The digest chunk for `sha`. Its ids come from the hash, so that the frame is a function of
/// the hash alone and `inspect` can rebuild it.
pub fn message(blueprint: &StoreId, sha: &Sha) -> Result<LogMsg, String> {
    let half = |i: usize| u128::from_be_bytes(sha[i..i + 16].try_into().expect("16 bytes"));
    let text = format!("{PREFIX}{}", hex(sha));
    let chunk = Chunk::builder_with_id(ChunkId::from_u128(half(0)), ENTITY)
        .with_archetype(RowId::from_u128(half(16)), TimePoint::default(), &TextDocument::new(text))
        .build()
        .map_err(|e| format!("the digest chunk: {e}"))?;
    let arrow = chunk.to_arrow_msg().map_err(|e| format!("the digest chunk: {e}"))?;
    Ok(LogMsg::ArrowMsg(blueprint.clone(), arrow))
}

/// The frame (16-byte header and payload) the encoder writes for `msg`.
pub fn frame(msg: &LogMsg) -> Result<Vec<u8>, String> {
    let e = |e: re_log_encoding::EncodeError| format!("encoding the digest chunk: {e}");
    let mut encoder = Encoder::local().map_err(e)?;
    encoder.do_not_emit_footer();
    let n = encoder.append(msg).map_err(e)? as usize;
    let bytes = encoder.into_inner().map_err(e)?;
    Ok(bytes[bytes.len() - n..].to_vec())
}
