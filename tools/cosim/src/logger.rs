//! Per-instance storage of the messages an FMU logs.
//!
//! Each [`crate::Instance`] owns one boxed [`LogSink`] and passes its address as the
//! FMI component environment. The C logger (`logger.c`) formats the message and calls
//! the sink's `forward` function through that pointer, so messages land in the right
//! instance's buffer without any global table, whichever thread the FMU logs from.

use std::collections::VecDeque;
use std::ffi::{CStr, c_char, c_int, c_void};
use std::fmt;
use std::sync::Mutex;

use fmi2::types::Status;

/// How many messages an instance keeps; older ones are dropped first, so that a
/// chatty FMU cannot grow memory without bound over a long run.
const CAPACITY: usize = 1000;

/// One message from an FMU's logger callback.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LogMessage {
    /// The instance name the FMU passed.
    pub instance: String,
    /// The status the message was logged with.
    pub status: Status,
    /// The log category.
    pub category: String,
    /// The message, formatted.
    pub message: String,
}

impl fmt::Display for LogMessage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}] {} {}: {}", self.instance, self.status, self.category, self.message)
    }
}

type ForwardFn = unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char);

#[derive(Debug, Default)]
struct Buffer {
    messages: VecDeque<LogMessage>,
    /// Messages ever received, including dropped ones: a mark for "since this call".
    total: u64,
}

/// The component environment of one instance.
#[repr(C)]
#[derive(Debug)]
pub(crate) struct LogSink {
    /// Must stay the first field: `logger.c` reads it through the environment pointer.
    forward: ForwardFn,
    buffer: Mutex<Buffer>,
    echo: bool,
    /// The instance's name, for FMI 3.0's logger, which is not passed one.
    instance: String,
}

impl LogSink {
    /// A sink that stores messages, and prints them to stderr too when `echo`.
    #[cfg(test)]
    pub(crate) fn new(echo: bool) -> Self {
        LogSink::named(echo, "")
    }

    /// A sink for the instance called `instance`.
    pub(crate) fn named(echo: bool, instance: &str) -> Self {
        LogSink { forward, buffer: Mutex::new(Buffer::default()), echo, instance: instance.to_owned() }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Buffer> {
        // A panic while holding the lock cannot leave the buffer inconsistent.
        self.buffer.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// Count of messages received so far, to pass to [`LogSink::since`].
    pub(crate) fn mark(&self) -> u64 {
        self.lock().total
    }

    /// The messages received after `mark` (as far as they are still kept).
    pub(crate) fn since(&self, mark: u64) -> Vec<LogMessage> {
        let buffer = self.lock();
        let new = (buffer.total - mark).min(buffer.messages.len() as u64) as usize;
        buffer.messages.iter().skip(buffer.messages.len() - new).cloned().collect()
    }

    /// All kept messages.
    pub(crate) fn messages(&self) -> Vec<LogMessage> {
        self.lock().messages.iter().cloned().collect()
    }

    /// Remove and return all kept messages.
    pub(crate) fn take(&self) -> Vec<LogMessage> {
        self.lock().messages.drain(..).collect()
    }

    fn push(&self, message: LogMessage) {
        if self.echo {
            eprintln!("{message}");
        }
        let mut buffer = self.lock();
        if buffer.messages.len() == CAPACITY {
            buffer.messages.pop_front();
        }
        buffer.messages.push_back(message);
        buffer.total += 1;
    }
}

/// Copy a C string that may be NULL or not UTF-8.
///
/// # Safety
/// `s` is NULL or points to a NUL-terminated string.
unsafe fn text(s: *const c_char) -> String {
    if s.is_null() {
        return String::new();
    }
    // SAFETY: non-null and NUL-terminated by the caller's contract.
    unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
}

/// Called by `logger.c` with the formatted message.
unsafe extern "C" fn forward(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    // A panic must not unwind into the FMU's C frames; dropping the message is the
    // lesser evil.
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: logger.c calls this only with the environment cosim passed to
        // fmi2Instantiate, which points to a LogSink that outlives the FMU instance
        // (Instance frees the FMU before dropping its sink). The strings are the
        // FMU's NUL-terminated strings or NULL, valid for the duration of the call.
        let (sink, message) = unsafe {
            (
                &*(env as *const LogSink),
                LogMessage {
                    instance: text(instance),
                    status: Status::from_raw(status),
                    category: text(category),
                    message: text(message),
                },
            )
        };
        sink.push(message);
    });
}

/// FMI 3.0's `fmi3LogMessageCallback`: the message is plain text, not a printf format,
/// so it needs no C; the instance name is the sink's.
///
/// # Safety
/// `env` is the environment this crate passed to `fmi3InstantiateCoSimulation` (a
/// live [`LogSink`]); the strings are NULL or NUL-terminated.
pub(crate) unsafe extern "C" fn log_message3(
    env: *mut c_void,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    // As in `forward`: no panic may unwind into the FMU.
    let _ = std::panic::catch_unwind(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: see the function's contract.
        let sink = unsafe { &*(env as *const LogSink) };
        // SAFETY: NULL or NUL-terminated, valid for the duration of the call.
        let (category, message) = unsafe { (text(category), text(message)) };
        // fmi3Status has fmi2Status's numbers for OK … Fatal.
        sink.push(LogMessage { instance: sink.instance.clone(), status: Status::from_raw(status), category, message });
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ffi;
    use std::ffi::CString;

    #[test]
    fn the_c_logger_formats_printf_arguments_and_files_them_by_environment() {
        let a = Box::new(LogSink::new(false));
        let b = Box::new(LogSink::new(false));
        let name = CString::new("inst").unwrap();
        let category = CString::new("logAll").unwrap();
        let format = CString::new("x = %d, s = %s, %.2f%%").unwrap();
        let word = CString::new("word").unwrap();
        let mark = a.mark();
        // SAFETY: the environment is a live LogSink, the strings are NUL-terminated,
        // and the arguments match the format.
        unsafe {
            ffi::cosim_logger(
                &*a as *const LogSink as *mut c_void,
                name.as_ptr(),
                3,
                category.as_ptr(),
                format.as_ptr(),
                42 as c_int,
                word.as_ptr(),
                12.5f64,
            );
        }
        let got = a.since(mark);
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].message, "x = 42, s = word, 12.50%");
        assert_eq!(got[0].status, Status::Error);
        assert_eq!(got[0].instance, "inst");
        assert!(b.messages().is_empty());
    }

    #[test]
    fn the_fmi3_logger_files_plain_text_under_the_sinks_instance_name() {
        let sink = Box::new(LogSink::named(false, "plant"));
        let category = CString::new("logStatusError").unwrap();
        // Not a format: the percent signs arrive as written.
        let message = CString::new("100% of %s").unwrap();
        // SAFETY: the environment is a live LogSink and the strings are NUL-terminated.
        unsafe {
            log_message3(&*sink as *const LogSink as *mut c_void, 3, category.as_ptr(), message.as_ptr());
            log_message3(std::ptr::null_mut(), 3, category.as_ptr(), message.as_ptr());
        }
        let got = sink.messages();
        assert_eq!(got.len(), 1);
        assert_eq!((got[0].instance.as_str(), got[0].message.as_str()), ("plant", "100% of %s"));
        assert_eq!((got[0].status, got[0].category.as_str()), (Status::Error, "logStatusError"));
    }

    #[test]
    fn long_messages_are_not_truncated_and_the_buffer_is_bounded() {
        let sink = Box::new(LogSink::new(false));
        let long = "y".repeat(5000);
        let format = CString::new("%s!").unwrap();
        let arg = CString::new(long.clone()).unwrap();
        for _ in 0..CAPACITY + 5 {
            // SAFETY: as in the test above.
            unsafe {
                ffi::cosim_logger(
                    &*sink as *const LogSink as *mut c_void,
                    std::ptr::null(),
                    0,
                    std::ptr::null(),
                    format.as_ptr(),
                    arg.as_ptr(),
                );
            }
        }
        let messages = sink.messages();
        assert_eq!(messages.len(), CAPACITY);
        assert_eq!(messages[0].message, format!("{long}!"));
        assert_eq!(sink.since(sink.mark() - 2).len(), 2);
        assert_eq!(sink.take().len(), CAPACITY);
        assert!(sink.messages().is_empty());
    }
}
