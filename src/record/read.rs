//! Reading a recording back (`covert-twin inspect`, the tests). Every byte of the file is
//! untrusted: the framing, the footer's checksum and every length inside a payload are checked
//! before a decoder sees them, so a damaged file is refused with the byte where the damage shows,
//! and nothing is allocated beyond what the file can hold (an allocation failure aborts; no
//! `catch_unwind` stops it). rerun's decoders (protobuf, LZ4, Arrow IPC) then run on payloads
//! whose lengths fit, behind `catch_unwind` for the panics a malformed Arrow array can still
//! raise. The footer's manifest, which rerun writes with a checksum, must list exactly the
//! chunks the file holds, where it holds them. Last, the file's digest chunk must hold the hash
//! of every byte before it (`digest`), so that a change inside a chunk's data is seen too.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Read;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use re_log_encoding::{CachingApplicationIdInjector, Decodable, StreamFooter, ToApplication};
use re_protos::log_msg::v1alpha1 as proto;
use rerun::external::arrow::ipc;
use rerun::log::{Chunk, LogMsg};

use super::{digest, RecordError};

/// What a recording holds, read back from the file (for checks and `covert-twin inspect`).
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Contents {
    /// Entity path → number of rows logged to it.
    pub entities: BTreeMap<String, usize>,
    /// Timeline → number of distinct times it carries.
    pub timelines: BTreeMap<String, usize>,
    pub messages: usize,
    /// How the recording's blueprint is sent: `[make_active, make_default]` of its activation
    /// command, or None without one.
    pub blueprint_activation: Option<[bool; 2]>,
    /// The SHA-256 of the bytes before the file's digest chunk, found equal to the one the chunk
    /// holds; None for a recording written without one (by an earlier covert-twin or another
    /// tool), where a change inside a chunk's data cannot be seen.
    pub digest: Option<String>,
}

impl Contents {
    /// What `covert-twin inspect` prints: the messages, the blueprint, the digest, then each
    /// timeline and entity.
    pub fn to_text(&self) -> String {
        let mut out = format!("{} messages\n", self.messages);
        out += &match self.blueprint_activation {
            Some([active, default]) => format!(
                "blueprint: {}{}\n",
                if active { "active" } else { "not active" },
                if default { ", default" } else { "" }
            ),
            None => "blueprint: none\n".into(),
        };
        out += &match &self.digest {
            Some(sha) => format!("digest: SHA-256 {sha}, every byte checked\n"),
            None => "digest: none (written without one): a change inside a chunk's data would go unseen\n".into(),
        };
        for (t, n) in &self.timelines {
            out += &format!("timeline {t:<16} {n} distinct times\n");
        }
        for (e, n) in &self.entities {
            out += &format!("{e:<40} {n} rows\n");
        }
        out
    }
}

const STREAM_HEADER: usize = 12;
const FRAME_HEADER: usize = 16;
const STREAM_FOOTER: usize = 32;
const END_FRAME: u64 = 0;
/// An LZ4 block expands at most 255-fold (a match's length grows by 255 per extra byte).
const LZ4_MAX_RATIO: u64 = 255;

/// One frame of an RRD stream.
struct Frame<'a> {
    /// Byte of the file where its header starts.
    at: usize,
    kind: u64,
    /// Header and payload, as rerun's frame decoder takes them.
    bytes: &'a [u8],
}

/// One RRD stream: its 12-byte header ("RRF2"), frames of a 16-byte header (kind, length) and a
/// payload, an end-of-stream frame whose payload is the RRD footer (the manifests), and the
/// 32-byte stream footer that locates the RRD footer and carries its checksum.
struct Stream<'a> {
    at: usize,
    frames: Vec<Frame<'a>>,
    /// The end frame's payload, and the byte where it starts.
    rrd_footer: &'a [u8],
    rrd_footer_at: usize,
}

/// Reads the whole file, refusing what is not a regular file (`/dev/zero` never ends).
fn read_file(path: &Path) -> Result<Vec<u8>, RecordError> {
    let io = |source| RecordError::Io { path: path.to_path_buf(), source };
    let file = crate::io::open_regular(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::InvalidInput => RecordError::Damaged { path: path.to_path_buf(), problem: e.to_string() },
        _ => io(e),
    })?;
    let meta = file.metadata().map_err(io)?;
    let mut bytes = Vec::new();
    file.take(meta.len()).read_to_end(&mut bytes).map_err(io)?;
    Ok(bytes)
}

fn u64_at(b: &[u8], pos: usize) -> u64 {
    u64::from_le_bytes(b[pos..pos + 8].try_into().expect("8 bytes"))
}

fn u32_at(b: &[u8], pos: usize) -> u32 {
    u32::from_le_bytes(b[pos..pos + 4].try_into().expect("4 bytes"))
}

/// Walks the framing of every stream in the file, checking each length against the bytes that
/// remain and each stream footer against its RRD footer.
fn streams(b: &[u8]) -> Result<Vec<Stream<'_>>, String> {
    if b.is_empty() {
        return Err("the file is empty".into());
    }
    let mut out = Vec::new();
    let mut pos = 0usize;
    while pos < b.len() {
        if b.len() - pos < STREAM_HEADER || &b[pos..pos + 4] != b"RRF2" {
            return Err(format!("no RRD stream header at byte {pos}"));
        }
        let at = pos;
        pos += STREAM_HEADER;
        let mut frames = Vec::new();
        let (rrd_footer, rrd_footer_at) = loop {
            if b.len() - pos < FRAME_HEADER {
                return Err(format!(
                    "truncated: the stream ends at byte {} inside a frame header, with no end-of-stream frame",
                    b.len()
                ));
            }
            let kind = u64_at(b, pos);
            let len = u64_at(b, pos + 8);
            let left = (b.len() - pos - FRAME_HEADER) as u64;
            if kind > 3 {
                return Err(format!("damaged: unknown frame kind {kind} at byte {pos}"));
            }
            if len > left {
                return Err(format!("damaged or truncated: the frame at byte {pos} claims {len} bytes, {left} remain"));
            }
            let end = pos + FRAME_HEADER + len as usize;
            if kind == END_FRAME {
                let span = (&b[pos + FRAME_HEADER..end], pos + FRAME_HEADER);
                pos = end;
                break span;
            }
            frames.push(Frame { at: pos, kind, bytes: &b[pos..end] });
            pos = end;
        };
        if b.len() - pos < STREAM_FOOTER || &b[pos + STREAM_FOOTER - 12..pos + STREAM_FOOTER - 4] != b"RRF2FOOT" {
            return Err(format!("truncated: the stream footer is missing after byte {pos}"));
        }
        check_stream_footer(&b[pos..pos + STREAM_FOOTER], pos, rrd_footer, rrd_footer_at - at)?;
        pos += STREAM_FOOTER;
        out.push(Stream { at, frames, rrd_footer, rrd_footer_at });
    }
    Ok(out)
}

/// The stream footer (one entry: the RRD footer's span from the stream's start, its xxh32;
/// then "RRF2", "FOOT" and the entry count) must point at the end frame's payload, and the
/// payload must have its checksum.
fn check_stream_footer(f: &[u8], at: usize, rrd_footer: &[u8], offset: usize) -> Result<(), String> {
    let entries = u32_at(f, 28);
    if entries != 1 {
        return Err(format!("damaged: the stream footer at byte {at} lists {entries} RRD footers, rerun writes one"));
    }
    let (start, len) = (u64_at(f, 0), u64_at(f, 8));
    if start != offset as u64 || len != rrd_footer.len() as u64 {
        return Err(format!(
            "damaged: the stream footer at byte {at} locates the RRD footer at {start}+{len}, the end frame holds it at {offset}+{}",
            rrd_footer.len()
        ));
    }
    let (want, got) = (u32_at(f, 16), StreamFooter::compute_crc(rrd_footer));
    if want != got {
        return Err(format!("damaged: the RRD footer before byte {at} fails its checksum (xxh32 {got:#010x}, the stream footer says {want:#010x})"));
    }
    Ok(())
}

/// Checks an Arrow IPC stream's framing before Arrow reads it: every message's metadata is a
/// verified flatbuffer, and every length the metadata gives (the body, each buffer, each array's
/// length and null count) fits in the bytes that hold it. Arrow allocates the body's length
/// before reading it, so an unchecked length is an abort.
fn check_ipc(data: &[u8]) -> Result<(), String> {
    let mut pos = 0usize;
    while data.len() - pos >= 4 {
        let mut meta_len = u32_at(data, pos) as i32;
        pos += 4;
        if meta_len == -1 {
            // The continuation marker; the length follows.
            if data.len() - pos < 4 {
                return Err("the Arrow stream ends inside a message length".into());
            }
            meta_len = u32_at(data, pos) as i32;
            pos += 4;
        }
        if meta_len == 0 {
            return Ok(());
        }
        let left = data.len() - pos;
        if meta_len < 0 || meta_len as usize > left {
            return Err(format!("an Arrow message claims {meta_len} bytes of metadata, {left} remain"));
        }
        let message = ipc::root_as_message(&data[pos..pos + meta_len as usize])
            .map_err(|e| format!("an Arrow message's metadata is malformed: {e}"))?;
        pos += meta_len as usize;
        let body = message.bodyLength();
        let left = data.len() - pos;
        if body < 0 || body as u64 > left as u64 {
            return Err(format!("an Arrow message claims a body of {body} bytes, {left} remain"));
        }
        let batch =
            message.header_as_record_batch().or_else(|| message.header_as_dictionary_batch().and_then(|d| d.data()));
        if let Some(batch) = batch {
            check_batch(&batch, body as u64)?;
        }
        pos += body as usize;
    }
    Ok(())
}

fn check_batch(batch: &ipc::RecordBatch<'_>, body: u64) -> Result<(), String> {
    if batch.compression().is_some() {
        return Err("an Arrow batch uses IPC buffer compression, which rerun never writes".into());
    }
    // No array is longer than 8 rows per body byte (a validity bit each) unless it holds no
    // buffers at all (Arrow's null type); the slack keeps such arrays, bounded.
    let max_rows = body.saturating_mul(8).saturating_add(1 << 16);
    let fits = |n: i64| n >= 0 && (n as u64) <= max_rows;
    if !fits(batch.length()) {
        return Err(format!("an Arrow batch claims {} rows in a body of {body} bytes", batch.length()));
    }
    for b in batch.buffers().into_iter().flatten() {
        let (offset, length) = (b.offset(), b.length());
        if offset < 0 || length < 0 || (offset as u64).saturating_add(length as u64) > body {
            return Err(format!("an Arrow buffer at {offset}+{length} lies outside its body of {body} bytes"));
        }
    }
    for node in batch.nodes().into_iter().flatten() {
        if !fits(node.length()) || node.null_count() < 0 || node.null_count() > node.length() {
            return Err(format!(
                "an Arrow array claims {} rows ({} null) in a body of {body} bytes",
                node.length(),
                node.null_count()
            ));
        }
    }
    Ok(())
}

/// Checks a chunk's payload as rerun would unpack it (LZ4 or raw, then Arrow IPC) and leaves
/// it unpacked, so that rerun's decoder reads the checked IPC bytes and does not decompress
/// them again.
fn unpack_arrow_payload(msg: &mut proto::ArrowMsg) -> Result<(), String> {
    use re_protos::common::v1alpha1::Compression;
    let payload = &msg.payload[..];
    match msg.compression() {
        Compression::None | Compression::Unspecified => check_ipc(payload),
        Compression::Lz4 => {
            let size = msg.uncompressed_size;
            let most = (payload.len() as u64).saturating_mul(LZ4_MAX_RATIO).saturating_add(64);
            if size > most {
                return Err(format!(
                    "its LZ4 payload of {} bytes claims to expand to {size}, more than LZ4 can",
                    payload.len()
                ));
            }
            let mut out = vec![0u8; size as usize];
            let n = re_log_encoding::external::lz4_flex::block::decompress_into(payload, &mut out)
                .map_err(|e| format!("its LZ4 payload does not decompress: {e}"))?;
            if n as u64 != size {
                return Err(format!("its LZ4 payload expands to {n} bytes, the message says {size}"));
            }
            check_ipc(&out)?;
            msg.payload = out.into();
            msg.compression = Compression::None as i32;
            Ok(())
        }
    }
}

/// Runs one of rerun's decoders on bytes already checked, turning its errors and panics into
/// a message.
fn guarded<T, E: std::fmt::Display>(decode: impl FnOnce() -> Result<T, E>) -> Result<T, String> {
    match catch_unwind(AssertUnwindSafe(decode)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(e.to_string()),
        Err(panic) => {
            let what = panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied())
                .unwrap_or("no message");
            Err(format!("the decoder failed ({what})"))
        }
    }
}

/// One chunk as the file holds it: its id, where its payload lies from the stream's start,
/// its entity and rows. The manifest must list the same.
#[derive(Debug, PartialEq)]
struct ChunkPlace {
    id: String,
    offset: u64,
    size: u64,
    entity: String,
    rows: u64,
}

/// Decodes a `.rrd` file with rerun's own decoders, after checking every length in it.
pub fn inspect(path: &Path) -> Result<Contents, RecordError> {
    let bytes = read_file(path)?;
    contents(&bytes).map_err(|problem| RecordError::Damaged { path: path.to_path_buf(), problem })
}

/// What the bytes of a recording hold, or why they are not a whole recording (naming the byte).
pub fn contents(bytes: &[u8]) -> Result<Contents, String> {
    let streams = streams(bytes)?;
    let mut out = Contents::default();
    let mut times: BTreeMap<String, BTreeSet<i64>> = BTreeMap::new();
    let mut ids = CachingApplicationIdInjector::default();
    let mut blueprint = None;
    for stream in &streams {
        let mut held: BTreeMap<String, Vec<ChunkPlace>> = BTreeMap::new();
        for (i, frame) in stream.frames.iter().enumerate() {
            let at = frame.at;
            let bad = |what: String| format!("the frame at byte {at}: {what}");
            let msg = guarded(|| Option::<proto::log_msg::Msg>::from_rrd_bytes(frame.bytes)).map_err(bad)?;
            let mut msg = msg.ok_or_else(|| bad(format!("kind {} decodes as an end frame", frame.kind)))?;
            if let proto::log_msg::Msg::ArrowMsg(arrow) = &mut msg {
                unpack_arrow_payload(arrow).map_err(bad)?;
            }
            let msg = guarded(|| msg.to_application((&mut ids, None))).map_err(bad)?;
            out.messages += 1;
            match &msg {
                LogMsg::BlueprintActivationCommand(cmd) => {
                    out.blueprint_activation = Some([cmd.make_active, cmd.make_default])
                }
                LogMsg::ArrowMsg(store, arrow) => {
                    let chunk = guarded(|| Chunk::from_arrow_msg(arrow)).map_err(bad)?;
                    held.entry(format!("{store:?}")).or_default().push(ChunkPlace {
                        id: chunk.id().to_string(),
                        offset: (at + FRAME_HEADER - stream.at) as u64,
                        size: (frame.bytes.len() - FRAME_HEADER) as u64,
                        entity: chunk.entity_path().to_string(),
                        rows: chunk.num_rows() as u64,
                    });
                    if store.kind() == rerun::StoreKind::Blueprint
                        && chunk.entity_path() == &rerun::EntityPath::from(digest::ENTITY)
                    {
                        if i + 1 != stream.frames.len() {
                            return Err(bad("the digest chunk is not the stream's last".into()));
                        }
                        let store = blueprint
                            .as_ref()
                            .ok_or_else(|| bad("a digest chunk with no blueprint store before it".into()))?;
                        let sha = digest::sha256(&bytes[..at]);
                        if digest::frame(&digest::message(store, &sha).map_err(bad)?).map_err(bad)? != frame.bytes {
                            return Err(bad(format!("the digest chunk does not hold the SHA-256 of bytes 0..{at}: a byte before it was changed")));
                        }
                        out.digest = Some(digest::hex(&sha));
                    }
                    // The blueprint (the viewer's layout) is a store of its own: only the recording counts.
                    if store.kind() == rerun::StoreKind::Recording {
                        *out.entities.entry(chunk.entity_path().to_string()).or_default() += chunk.num_rows();
                        for (name, column) in chunk.timelines() {
                            times.entry(name.to_string()).or_default().extend(column.times_raw().iter().copied());
                        }
                    }
                }
                LogMsg::SetStoreInfo(info) => {
                    if info.info.store_id.kind() == rerun::StoreKind::Blueprint {
                        blueprint = Some(info.info.store_id.clone());
                    }
                }
            }
        }
        check_manifests(stream, &held)?;
    }
    out.timelines = times.into_iter().map(|(k, v)| (k, v.len())).collect();
    Ok(out)
}

/// The RRD footer's manifests (checksummed) against the chunks the stream holds.
fn check_manifests(stream: &Stream<'_>, held: &BTreeMap<String, Vec<ChunkPlace>>) -> Result<(), String> {
    let at = stream.rrd_footer_at;
    let bad = |what: String| format!("the RRD footer at byte {at}: {what}");
    let footer = guarded(|| proto::RrdFooter::from_rrd_bytes(stream.rrd_footer)).map_err(bad)?;
    let footer = guarded(|| footer.to_application(())).map_err(bad)?;
    let mut listed: BTreeMap<String, Vec<ChunkPlace>> = BTreeMap::new();
    for (store, m) in &footer.manifests {
        let rows = guarded(|| -> Result<Vec<ChunkPlace>, re_log_encoding::CodecError> {
            let ids = m.col_chunk_id()?;
            let offsets = m.col_chunk_byte_offset()?;
            let sizes = m.col_chunk_byte_size()?;
            let entities = m.col_chunk_entity_path()?;
            let rows = m.col_chunk_num_rows()?;
            Ok(ids
                .zip(offsets)
                .zip(sizes)
                .zip(entities)
                .zip(rows)
                .map(|((((id, offset), size), entity), rows)| ChunkPlace {
                    id: id.to_string(),
                    offset,
                    size,
                    entity: entity.to_string(),
                    rows,
                })
                .collect())
        })
        .map_err(bad)?;
        listed.insert(format!("{store:?}"), rows);
    }
    if listed.len() != held.len() || listed.keys().ne(held.keys()) {
        return Err(bad(format!(
            "its manifests cover {} stores, the stream holds chunks of {}",
            listed.len(),
            held.len()
        )));
    }
    for (store, chunks) in held {
        let want = &listed[store];
        if want.len() != chunks.len() {
            return Err(bad(format!("its manifest lists {} chunks, the stream holds {}", want.len(), chunks.len())));
        }
        if let Some((w, h)) = want.iter().zip(chunks).find(|(w, h)| w != h) {
            return Err(bad(format!("its manifest lists {w:?}, the stream holds {h:?} there")));
        }
    }
    Ok(())
}
