//! Whole-file writes: a crash never leaves a half-written plan, report or recording.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Paths to remove if the process is interrupted: the temporary files being written and the
/// staging folder of `run`.
static PARTIAL: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn partial() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    PARTIAL.lock().unwrap_or_else(|p| p.into_inner())
}

/// Registers a partial output (a temporary file or a staging folder) to remove on
/// SIGINT/SIGTERM.
fn remove_on_interrupt(path: &Path) {
    partial().push(path.to_path_buf());
}

/// Forgets a partial output: it was published or removed.
fn forget_on_interrupt(path: &Path) {
    partial().retain(|p| p != path);
}

/// The folder a path's file lives in ("." for a bare name).
fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// A path's file name, or `fallback`.
fn name_of(path: &Path, fallback: &str) -> String {
    path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| fallback.into())
}

/// The write end of the pipe the signal handler reports on (-1 before it is set up).
#[cfg(unix)]
static SIGNAL_PIPE: std::sync::atomic::AtomicI32 = std::sync::atomic::AtomicI32::new(-1);

#[cfg(unix)]
extern "C" fn on_signal(sig: libc::c_int) {
    // Only async-signal-safe work here: one byte down the pipe.
    let fd = SIGNAL_PIPE.load(std::sync::atomic::Ordering::Relaxed);
    let byte = sig as u8;
    // SAFETY: write(2) is async-signal-safe; the byte lives on this frame.
    unsafe {
        libc::write(fd, (&byte as *const u8).cast(), 1);
    }
}

/// On SIGINT or SIGTERM, whichever thread receives it, a thread of its own removes the
/// registered partial outputs and exits with 128 + the signal. A handler (not a blocked mask)
/// catches the signals, because a library may start threads of its own before `main` (OpenBLAS
/// did, in its constructor, when the SDR linked it), and a signal delivered to one of those
/// with the default action would end the process without the clean-up. Call first thing in
/// `main`.
#[cfg(unix)]
pub fn clean_up_on_signals() {
    // SAFETY: plain libc calls on descriptors and a sigaction owned by this function; the
    // handler only writes to the pipe; the clean-up runs in an ordinary thread.
    unsafe {
        let mut fds = [0 as libc::c_int; 2];
        if libc::pipe(fds.as_mut_ptr()) != 0 {
            return;
        }
        for fd in fds {
            libc::fcntl(fd, libc::F_SETFD, libc::FD_CLOEXEC);
        }
        SIGNAL_PIPE.store(fds[1], std::sync::atomic::Ordering::Relaxed);
        let read_end = fds[0];
        std::thread::spawn(move || {
            let mut byte = 0u8;
            if libc::read(read_end, (&mut byte as *mut u8).cast(), 1) == 1 {
                INTERRUPTED.store(true, std::sync::atomic::Ordering::SeqCst);
                // The lock is held to the exit: no new partial output is registered (and so
                // created) after the clean-up.
                let mut registered = partial();
                remove_all(&mut registered);
                // A closed stderr must not stop the exit.
                let _ = writeln!(std::io::stderr(), "interrupted: partial outputs removed");
                std::process::exit(128 + byte as i32);
            }
        });
        let mut action: libc::sigaction = std::mem::zeroed();
        action.sa_sigaction = on_signal as *const () as usize;
        action.sa_flags = libc::SA_RESTART;
        libc::sigemptyset(&mut action.sa_mask);
        for sig in [libc::SIGINT, libc::SIGTERM] {
            libc::sigaction(sig, &action, std::ptr::null_mut());
        }
    }
}

#[cfg(not(unix))]
pub fn clean_up_on_signals() {}

/// Whether a SIGINT/SIGTERM is being handled.
static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Parks the calling thread for good if an interruption is being handled: its clean-up
/// thread reports it and exits the process, and an error the clean-up caused (a file it
/// removed from under a writer) must not be reported in its place.
pub fn wait_if_interrupted() {
    while INTERRUPTED.load(std::sync::atomic::Ordering::SeqCst) {
        std::thread::park_timeout(std::time::Duration::from_secs(1));
    }
}

/// Which standard stream [`write_std`] writes to.
#[derive(Debug, Clone, Copy)]
pub enum Std {
    Out,
    Err,
}

/// Writes to stdout or stderr. A stream the reader closed (`covert-twin check … | head -1`)
/// ends the program as it ends a shell tool, by SIGPIPE, after the partial outputs are
/// removed; never a panic. Other write errors are dropped, as a terminal's would be.
/// [`say!`](crate::say) and [`tell!`](crate::tell) call it.
pub fn write_std(stream: Std, args: std::fmt::Arguments<'_>) {
    let written = match stream {
        Std::Out => std::io::stdout().lock().write_fmt(args),
        Std::Err => std::io::stderr().lock().write_fmt(args),
    };
    if written.is_err_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe) {
        closed_stream();
    }
}

/// The end of a program whose output stream is closed: another thread handling a signal
/// meanwhile finishes its own clean-up; else the partial outputs go, and SIGPIPE (its default
/// action restored) ends the process, as it ends `cat` or `grep`.
fn closed_stream() -> ! {
    INTERRUPTED.store(true, std::sync::atomic::Ordering::SeqCst);
    let mut registered = partial();
    remove_all(&mut registered);
    #[cfg(unix)]
    // SAFETY: restoring a signal's default action and raising it are plain libc calls.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
        libc::raise(libc::SIGPIPE);
    }
    std::process::exit(128 + 13)
}

/// `println!` that ends the program quietly on a closed stdout ([`write_std`]).
#[macro_export]
macro_rules! say {
    () => { $crate::io::write_std($crate::io::Std::Out, format_args!("\n")) };
    ($($arg:tt)*) => { $crate::io::write_std($crate::io::Std::Out, format_args!("{}\n", format_args!($($arg)*))) };
}

/// `eprintln!` that ends the program quietly on a closed stderr ([`write_std`]).
#[macro_export]
macro_rules! tell {
    ($($arg:tt)*) => { $crate::io::write_std($crate::io::Std::Err, format_args!("{}\n", format_args!($($arg)*))) };
}

/// Removes every registered path (on a signal). A folder is removed again while it still
/// exists: a writer that had its file open (a recording's sink thread) may recreate an entry
/// between the listing and the rmdir.
fn remove_all(registered: &mut Vec<PathBuf>) {
    for p in registered.drain(..) {
        if p.is_dir() {
            for _ in 0..20 {
                if std::fs::remove_dir_all(&p).is_ok() || !p.exists() {
                    break;
                }
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
        } else {
            let _ = std::fs::remove_file(&p);
        }
    }
}

/// Where an output file really goes: through a symlink to its target; an existing path that
/// is not a regular file (a directory, a device node, a FIFO) is refused, never replaced.
pub fn output_target(path: &Path) -> std::io::Result<PathBuf> {
    let target = match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => std::fs::canonicalize(path).or_else(|_| std::fs::read_link(path))?,
        _ => path.to_path_buf(),
    };
    match std::fs::metadata(&target) {
        Ok(m) if !m.is_file() => Err(std::io::Error::other("exists and is not a regular file: refusing to replace it")),
        _ => Ok(target),
    }
}

/// Checks, before any long work, that `path` can be written: its target is not a special
/// file and its folder takes a new file.
pub fn check_writable(path: &Path) -> std::io::Result<()> {
    let target = output_target(path)?;
    let probe = folder_of(&target).join(format!(".covert-twin-probe{}", std::process::id()));
    std::fs::File::create(&probe)?;
    std::fs::remove_file(&probe)
}

/// The one whole-file write: `fill` writes a temporary file beside `path` (registered for
/// removal on SIGINT/SIGTERM), which is synced and renamed over `path` (through a symlink to
/// its target; a special file is refused); on any error the temporary file goes.
pub fn write_whole<E>(
    path: &Path,
    fill: impl FnOnce(&Path) -> Result<(), E>,
    io: impl Fn(std::io::Error) -> E,
) -> Result<(), E> {
    let target = output_target(path).map_err(&io)?;
    let tmp = folder_of(&target).join(format!(".{}.tmp{}", name_of(&target, "out"), std::process::id()));
    remove_on_interrupt(&tmp);
    let result = fill(&tmp).and_then(|()| {
        std::fs::File::open(&tmp).and_then(|f| f.sync_all()).map_err(&io)?;
        std::fs::rename(&tmp, &target).map_err(&io)
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    forget_on_interrupt(&tmp);
    result
}

/// Writes `bytes` whole (see [`write_whole`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_whole(path, |tmp| std::fs::File::create(tmp).and_then(|mut f| f.write_all(bytes)), |e| e)
}

/// Serialises `value` as pretty JSON and writes it whole.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> std::io::Result<()> {
    let mut text = serde_json::to_vec_pretty(value).map_err(std::io::Error::other)?;
    text.push(b'\n');
    write_atomic(path, &text)
}

/// A file that could not be written, named by its path.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct WriteError {
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

/// [`write_json`], its error naming the file.
pub fn save_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), WriteError> {
    write_json(path, value).map_err(|source| WriteError { path: path.to_path_buf(), source })
}

/// Opens a regular file for reading, refusing anything else (a FIFO, a device, a folder)
/// before any read: the open does not block (a FIFO without a writer would wait forever), and
/// the type is the opened file's own, so a file swapped in after a look is caught too.
pub fn open_regular(path: &Path) -> std::io::Result<std::fs::File> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path)?;
    let kind = file.metadata()?.file_type();
    if !kind.is_file() {
        let what = if kind.is_dir() { "a folder" } else { "a device, a pipe or a socket" };
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, format!("not a regular file ({what})")));
    }
    Ok(file)
}

/// Reads a regular text file of at most `limit` bytes ([`open_regular`]); a longer one is an
/// error, not a read until memory runs out.
pub fn read_limited(path: &Path, limit: u64) -> std::io::Result<String> {
    use std::io::Read;
    let mut bytes = Vec::new();
    open_regular(path)?.take(limit + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(std::io::Error::other(format!("larger than the {} MiB this tool reads", limit >> 20)));
    }
    String::from_utf8(bytes).map_err(|_| std::io::Error::other("not UTF-8 text"))
}

/// The file `run` writes into every folder it publishes: how a later `run` knows the folder
/// for one of its own outputs.
pub const RUN_MARKER: &str = ".covert-twin-run";

/// The files a `run` folder holds: the marker and the three outputs. A later `run` replaces
/// these and nothing else.
pub const RUN_FILES: [&str; 4] = [RUN_MARKER, "plan.json", "report.json", "recording.rrd"];

/// A folder of outputs published together: written into a staging folder beside it, then
/// swapped in with one atomic exchange, so a crash leaves either the old set or the new one.
/// Only a new folder, an empty one, or an earlier `run`'s (its marker and outputs, nothing
/// else) is taken: a file this tool did not write is never replaced or removed.
pub struct Staged {
    /// The folder the user named, and the staging folder being filled.
    pub target: PathBuf,
    pub staging: PathBuf,
}

/// Why `run --out` refuses a folder.
#[derive(Debug, thiserror::Error)]
pub enum OutFolderError {
    #[error("is a symlink: give the folder itself")]
    Symlink,
    #[error("exists and is not a folder")]
    NotAFolder,
    #[error("is the current folder or one above it: give a folder of its own (e.g. --out out)")]
    HoldsCurrentFolder,
    #[error("holds files this tool did not write ({0}): give a new or empty folder, or one an earlier `run` wrote")]
    Foreign(String),
    #[error("{0}")]
    Io(#[from] std::io::Error),
}

impl From<OutFolderError> for std::io::Error {
    fn from(e: OutFolderError) -> std::io::Error {
        match e {
            OutFolderError::Io(e) => e,
            other => std::io::Error::other(other.to_string()),
        }
    }
}

/// The entries of `folder` that a `run` did not write: all of them where the marker is
/// absent, else those outside [`RUN_FILES`]. Names are sorted, so messages are stable.
fn foreign_entries(folder: &Path) -> std::io::Result<Vec<String>> {
    let mut names: Vec<String> =
        std::fs::read_dir(folder)?.flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    let ours = names.iter().any(|n| n == RUN_MARKER);
    names.retain(|n| !ours || !RUN_FILES.contains(&n.as_str()));
    // Where the marker is present its folder is ours; the entries left are the user's. Where
    // it is absent, every entry is the user's, even one named plan.json.
    Ok(names)
}

/// Checks that `target` may be published into (see [`Staged`]).
fn check_out_folder(target: &Path) -> Result<(), OutFolderError> {
    match std::fs::symlink_metadata(target) {
        Ok(m) if m.file_type().is_symlink() => return Err(OutFolderError::Symlink),
        Ok(m) if !m.is_dir() => return Err(OutFolderError::NotAFolder),
        Ok(_) => {}
        Err(_) => return Ok(()),
    }
    // The exchange would move the current folder (or a folder above it) aside.
    let canonical = std::fs::canonicalize(target)?;
    if std::env::current_dir().and_then(std::fs::canonicalize).is_ok_and(|cwd| cwd.starts_with(&canonical)) {
        return Err(OutFolderError::HoldsCurrentFolder);
    }
    let foreign = foreign_entries(&canonical)?;
    if !foreign.is_empty() {
        let shown: Vec<&str> = foreign.iter().take(3).map(String::as_str).collect();
        let more = if foreign.len() > 3 { format!(" and {} more", foreign.len() - 3) } else { String::new() };
        return Err(OutFolderError::Foreign(format!("{}{more}", shown.join(", "))));
    }
    Ok(())
}

impl Staged {
    /// Checks the target (see [`Staged`]), makes the staging folder with the marker in it (so
    /// a folder that cannot be written fails before any work; removed on SIGINT/SIGTERM) and
    /// removes staging folders that crashed runs left behind.
    pub fn begin(target: &Path) -> Result<Staged, OutFolderError> {
        check_out_folder(target)?;
        let parent = folder_of(target);
        std::fs::create_dir_all(&parent)?;
        let prefix = format!(".{}.staging-", name_of(target, "out"));
        // Stale staging folders: their process is gone.
        for entry in std::fs::read_dir(&parent)?.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if let Some(pid) = name.strip_prefix(&prefix).and_then(|p| p.parse::<u32>().ok()) {
                if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
                    let _ = std::fs::remove_dir_all(entry.path());
                }
            }
        }
        let staging = parent.join(format!("{prefix}{}", std::process::id()));
        if staging.exists() {
            std::fs::remove_dir_all(&staging)?;
        }
        std::fs::create_dir(&staging)?;
        remove_on_interrupt(&staging);
        std::fs::write(staging.join(RUN_MARKER), "Written by `covert-twin run`: the next run into this folder replaces plan.json, report.json and recording.rrd, and refuses the folder if it holds anything else.\n")?;
        Ok(Staged { target: target.to_path_buf(), staging })
    }

    /// A file of the set, in the staging folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.staging.join(name)
    }

    /// Swaps the staging folder in for the target (renameat2 RENAME_EXCHANGE where the target
    /// exists), then removes the old set: only the files a `run` writes. Anything else found
    /// there (a file the user put in while this run planned) is moved into the new folder,
    /// never removed.
    pub fn publish(self) -> std::io::Result<()> {
        let swapped = if self.target.exists() {
            exchange(&self.staging, &self.target)
        } else {
            std::fs::rename(&self.staging, &self.target)
        };
        if swapped.is_ok() && self.staging.exists() {
            for name in RUN_FILES {
                let _ = std::fs::remove_file(self.staging.join(name));
            }
            for entry in std::fs::read_dir(&self.staging)?.flatten() {
                let kept = self.target.join(entry.file_name());
                if !kept.exists() {
                    std::fs::rename(entry.path(), kept)?;
                }
            }
            // Fails, and leaves the folder, only if an entry could not be moved back.
            let _ = std::fs::remove_dir(&self.staging);
            forget_on_interrupt(&self.staging);
            return Ok(());
        }
        // On failure the staging folder holds the new set, which goes.
        self.abandon();
        swapped
    }

    /// Removes the staging folder (on an error or a signal).
    pub fn abandon(&self) {
        let _ = std::fs::remove_dir_all(&self.staging);
        forget_on_interrupt(&self.staging);
    }
}

#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use std::os::unix::ffi::OsStrExt;
    let ca = std::ffi::CString::new(a.as_os_str().as_bytes()).map_err(std::io::Error::other)?;
    let cb = std::ffi::CString::new(b.as_os_str().as_bytes()).map_err(std::io::Error::other)?;
    // SAFETY: two valid NUL-terminated paths; renameat2 reads them and returns a status.
    let rc =
        unsafe { libc::renameat2(libc::AT_FDCWD, ca.as_ptr(), libc::AT_FDCWD, cb.as_ptr(), libc::RENAME_EXCHANGE) };
    if rc == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    // Without an atomic exchange: move the old set aside first, so that a crash in between
    // leaves it whole beside the new one.
    let aside = b.with_extension("old");
    std::fs::rename(b, &aside)?;
    std::fs::rename(a, b)?;
    std::fs::rename(&aside, a)
}

/// FNV-1a (64 bit) of a text, in hex: tells one input from another; not cryptographic.
pub fn fnv1a_hex(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}
