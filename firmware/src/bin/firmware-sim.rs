//! `firmware-sim`: the firmware's [`Controller`] behind a host pseudo-terminal, so that pyserial,
//! `screen`, `minicom` or a browser bridge talk to the same logic as the chip.
//!
//! ```text
//! cargo run -p firmware --features sim --bin firmware-sim -- [options]
//!
//!   --storage FILE     keep the configuration record in FILE and the stored program's in
//!                      FILE.program across runs (default: in memory)
//!   --status-every N   ticks between status frames in a binary session (default 1: 50 Hz)
//!   --ignore-stdin     keep running when stdin closes (for `firmware-sim < /dev/null &`)
//!   --no-banner        no power-up banner line
//! ```
//!
//! The first line on stdout is `PTY <path>` (flushed at once); open that path at any baud rate.
//! Nothing else goes to stdout; notes go to stderr. It ticks at 50 Hz in real time, feeds bytes
//! to the controller the moment they arrive, and writes replies as soon as they are queued.
//!
//! SIGUSR1 presses the board's button (BOOT on the C3): it runs the stored program, or stops
//! the one running ([`Controller::button_pressed`]).
//!
//! It exits cleanly, status 0, on SIGINT, SIGTERM or SIGHUP, and when its stdin reaches end of
//! file (unless `--ignore-stdin`): a test harness that starts it with a pipe on stdin can never
//! leave it running. It keeps its own handle on the pty's device side, so clients may open and
//! close the port as often as they like.
//!
//! Unix only (openpty, termios, poll), behind the `sim` feature so that chip builds skip it.

use std::ffi::CStr;
use std::fs;
use std::io::{self, Read, Write};
use std::os::raw::c_int;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::time::{Duration, Instant};

use firmware::controller::TICK_MS;
use firmware::ik_core::program::stored::MAX_PROGRAM_RECORD;
use firmware::ik_core::proto::Chip;
use firmware::storage::{MAX_RECORD, MemoryStorage, Storage, StorageError};
use firmware::{Controller, Options};

/// The signal that asked us to stop, or 0.
static SIGNAL: AtomicI32 = AtomicI32::new(0);
/// Set when stdin reached end of file.
static STDIN_CLOSED: AtomicBool = AtomicBool::new(false);
/// Set by SIGUSR1: the button was pressed.
static BUTTON: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(signal: c_int) {
    // Only an atomic store: async-signal-safe.
    SIGNAL.store(signal, Ordering::SeqCst);
}

extern "C" fn on_button(_: c_int) {
    BUTTON.store(true, Ordering::SeqCst);
}

struct Args {
    storage: Option<PathBuf>,
    status_every: u8,
    ignore_stdin: bool,
    banner: bool,
}

const USAGE: &str =
    "usage: firmware-sim [--storage FILE] [--status-every N] [--ignore-stdin] [--no-banner]";

fn parse_args() -> Result<Args, String> {
    let mut args = Args {
        storage: None,
        status_every: 1,
        ignore_stdin: false,
        banner: true,
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--storage" => {
                args.storage = Some(it.next().ok_or("--storage needs a file")?.into());
            }
            "--status-every" => {
                let n = it.next().ok_or("--status-every needs a number")?;
                args.status_every = n
                    .parse()
                    .ok()
                    .filter(|n| *n >= 1)
                    .ok_or("--status-every takes 1 to 255")?;
            }
            "--ignore-stdin" => args.ignore_stdin = true,
            "--no-banner" => args.banner = false,
            "-h" | "--help" => return Err(USAGE.into()),
            other => return Err(format!("unknown argument {other}\n{USAGE}")),
        }
    }
    Ok(args)
}

/// The configuration record in a file and the program record in a second one beside it
/// (`FILE.program`), each replaced atomically (write, then rename).
struct FileStorage {
    path: PathBuf,
}

impl FileStorage {
    fn program_path(&self) -> PathBuf {
        let mut name = self.path.clone().into_os_string();
        name.push(".program");
        name.into()
    }
}

/// Up to `max` bytes of the file at `path` into `buf` (none when it does not exist).
fn read_record(path: &Path, buf: &mut [u8], max: usize) -> Result<usize, StorageError> {
    match fs::read(path) {
        Ok(bytes) => {
            let n = bytes.len().min(buf.len()).min(max);
            buf[..n].copy_from_slice(&bytes[..n]);
            Ok(n)
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(0),
        Err(_) => Err(StorageError::Io),
    }
}

/// Replaces the file at `path` with `record`, atomically.
fn write_record(path: &Path, record: &[u8]) -> Result<(), StorageError> {
    let mut tmp = path.to_path_buf().into_os_string();
    tmp.push(".tmp");
    fs::write(&tmp, record).map_err(|_| StorageError::Io)?;
    fs::rename(&tmp, path).map_err(|_| StorageError::Io)
}

impl Storage for FileStorage {
    fn load(&mut self, buf: &mut [u8]) -> Result<usize, StorageError> {
        read_record(&self.path, buf, MAX_RECORD)
    }

    fn store(&mut self, record: &[u8]) -> Result<(), StorageError> {
        write_record(&self.path, record)
    }

    fn load_program(&mut self, buf: &mut [u8]) -> Result<usize, StorageError> {
        read_record(&self.program_path(), buf, MAX_PROGRAM_RECORD)
    }

    fn store_program(&mut self, record: &[u8]) -> Result<(), StorageError> {
        write_record(&self.program_path(), record)
    }
}

/// Either storage, so one controller type serves both.
enum SimStorage {
    Memory(Box<MemoryStorage>),
    File(FileStorage),
}

impl Storage for SimStorage {
    fn load(&mut self, buf: &mut [u8]) -> Result<usize, StorageError> {
        match self {
            Self::Memory(s) => s.load(buf),
            Self::File(s) => s.load(buf),
        }
    }

    fn store(&mut self, record: &[u8]) -> Result<(), StorageError> {
        match self {
            Self::Memory(s) => s.store(record),
            Self::File(s) => s.store(record),
        }
    }

    fn load_program(&mut self, buf: &mut [u8]) -> Result<usize, StorageError> {
        match self {
            Self::Memory(s) => s.load_program(buf),
            Self::File(s) => s.load_program(buf),
        }
    }

    fn store_program(&mut self, record: &[u8]) -> Result<(), StorageError> {
        match self {
            Self::Memory(s) => s.store_program(record),
            Self::File(s) => s.store_program(record),
        }
    }
}

/// The two ends of a pseudo-terminal, closed on drop.
struct Pty {
    master: c_int,
    slave: c_int,
    path: String,
}

impl Drop for Pty {
    fn drop(&mut self) {
        // SAFETY: both descriptors came from openpty and are closed exactly once, here.
        unsafe {
            libc::close(self.master);
            libc::close(self.slave);
        }
    }
}

fn last_error(what: &str) -> String {
    format!("{what}: {}", io::Error::last_os_error())
}

fn open_pty() -> Result<Pty, String> {
    let mut master: c_int = -1;
    let mut slave: c_int = -1;
    // SAFETY: openpty writes two descriptors into the pointed-to ints; the name, termios and
    // window-size arguments may be null.
    let rc = unsafe {
        libc::openpty(
            &mut master,
            &mut slave,
            std::ptr::null_mut(),
            std::ptr::null(),
            std::ptr::null(),
        )
    };
    if rc != 0 {
        return Err(last_error("openpty"));
    }
    // Owned from here on, so every early return closes both ends.
    let mut pty = Pty {
        master,
        slave,
        path: String::new(),
    };
    // Raw mode on the device side: no echo, no line editing, no CR/LF translation, 8 bits.
    // SAFETY: termios is plain data; tcgetattr fills it for a valid descriptor.
    let mut tio: libc::termios = unsafe { std::mem::zeroed() };
    // SAFETY: `slave` is a valid terminal descriptor and `tio` a valid termios.
    unsafe {
        if libc::tcgetattr(slave, &mut tio) != 0 {
            return Err(last_error("tcgetattr"));
        }
        libc::cfmakeraw(&mut tio);
        // A nominal 115200 baud for clients that look; a pty moves bytes at memory speed.
        libc::cfsetispeed(&mut tio, libc::B115200);
        libc::cfsetospeed(&mut tio, libc::B115200);
        if libc::tcsetattr(slave, libc::TCSANOW, &tio) != 0 {
            return Err(last_error("tcsetattr"));
        }
    }
    let mut name = [0 as libc::c_char; 256];
    // SAFETY: ttyname_r writes a NUL-terminated path of at most `name.len()` bytes.
    if unsafe { libc::ttyname_r(slave, name.as_mut_ptr(), name.len()) } != 0 {
        return Err(last_error("ttyname_r"));
    }
    // SAFETY: ttyname_r succeeded, so `name` holds a NUL-terminated string.
    pty.path = unsafe { CStr::from_ptr(name.as_ptr()) }
        .to_string_lossy()
        .into_owned();
    // SAFETY: fcntl on our own descriptor.
    unsafe {
        let flags = libc::fcntl(master, libc::F_GETFL);
        if flags < 0 || libc::fcntl(master, libc::F_SETFL, flags | libc::O_NONBLOCK) != 0 {
            return Err(last_error("fcntl"));
        }
    }
    Ok(pty)
}

fn install_signal_handlers() {
    let handler = on_signal as extern "C" fn(c_int) as libc::sighandler_t;
    // SAFETY: the handler only stores to an atomic; SIGPIPE is ignored so a write error is
    // reported as EPIPE instead of killing us.
    unsafe {
        for sig in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
            libc::signal(sig, handler);
        }
        libc::signal(libc::SIGPIPE, libc::SIG_IGN);
        libc::signal(
            libc::SIGUSR1,
            on_button as extern "C" fn(c_int) as libc::sighandler_t,
        );
    }
}

fn watch_stdin() {
    std::thread::spawn(|| {
        let mut buf = [0u8; 256];
        let mut stdin = io::stdin();
        loop {
            match stdin.read(&mut buf) {
                Ok(0) => break,
                Ok(_) => {}
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(_) => break,
            }
        }
        STDIN_CLOSED.store(true, Ordering::SeqCst);
    });
}

/// Reads everything waiting on the pty into the controller; `false` on a fatal error.
fn pump_in(pty: &Pty, controller: &mut Controller<SimStorage>) -> bool {
    let mut buf = [0u8; 512];
    loop {
        // SAFETY: reading into our own buffer from our own descriptor.
        let n = unsafe { libc::read(pty.master, buf.as_mut_ptr().cast(), buf.len()) };
        if n > 0 {
            controller.receive(&buf[..n as usize]);
            continue;
        }
        if n == 0 {
            return true;
        }
        let err = io::Error::last_os_error();
        return matches!(
            err.raw_os_error(),
            Some(libc::EAGAIN | libc::EINTR | libc::EIO)
        );
    }
}

/// Writes as much waiting output as the pty takes now.
fn pump_out(pty: &Pty, controller: &mut Controller<SimStorage>) {
    loop {
        let pending = controller.output();
        if pending.is_empty() {
            return;
        }
        // SAFETY: writing from the controller's buffer to our own descriptor.
        let n = unsafe { libc::write(pty.master, pending.as_ptr().cast(), pending.len()) };
        if n <= 0 {
            // Full (no client reading): the controller keeps what fits and drops the rest.
            return;
        }
        controller.consume_output(n as usize);
    }
}

fn run(args: Args) -> Result<(), String> {
    let pty = open_pty()?;
    install_signal_handlers();
    if !args.ignore_stdin {
        watch_stdin();
    }
    let storage = match &args.storage {
        Some(path) => SimStorage::File(FileStorage { path: path.clone() }),
        None => SimStorage::Memory(Box::new(MemoryStorage::new())),
    };
    let mut options = Options::new(Chip::Simulator);
    options.status_every = args.status_every;
    options.banner = args.banner;
    let mut controller = Controller::new(storage, options);

    {
        let mut out = io::stdout().lock();
        writeln!(out, "PTY {}", pty.path).map_err(|e| e.to_string())?;
        out.flush().map_err(|e| e.to_string())?;
    }

    let start = Instant::now();
    let period = Duration::from_millis(u64::from(TICK_MS));
    let mut next_tick = start;
    loop {
        let signal = SIGNAL.load(Ordering::SeqCst);
        if signal != 0 {
            eprintln!("firmware-sim: stopping on signal {signal}");
            return Ok(());
        }
        if STDIN_CLOSED.load(Ordering::SeqCst) {
            eprintln!("firmware-sim: stopping, stdin closed");
            return Ok(());
        }
        if BUTTON.swap(false, Ordering::SeqCst) {
            controller.button_pressed();
        }
        let now = Instant::now();
        if now >= next_tick {
            controller.tick(now.duration_since(start).as_millis() as u32);
            next_tick += period;
            if now >= next_tick + period {
                // Stalled (a debugger, a loaded machine): resume from now, no burst.
                next_tick = now + period;
            }
        }
        pump_out(&pty, &mut controller);
        let wait = next_tick.saturating_duration_since(Instant::now());
        // Round up so we wake at, not just before, the tick; cap so signals are seen promptly.
        let timeout_ms = (wait.as_micros().div_ceil(1000) as c_int).min(50);
        let mut fds = libc::pollfd {
            fd: pty.master,
            events: libc::POLLIN,
            revents: 0,
        };
        // SAFETY: one valid pollfd.
        let rc = unsafe { libc::poll(&mut fds, 1, timeout_ms) };
        if rc > 0 && fds.revents & libc::POLLIN != 0 && !pump_in(&pty, &mut controller) {
            return Err(last_error("read pty"));
        }
        // Reply at once, not at the next tick.
        pump_out(&pty, &mut controller);
    }
}

fn main() -> ExitCode {
    let args = match parse_args() {
        Ok(a) => a,
        Err(msg) => {
            eprintln!("{msg}");
            return ExitCode::from(2);
        }
    };
    match run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("firmware-sim: {msg}");
            ExitCode::FAILURE
        }
    }
}
