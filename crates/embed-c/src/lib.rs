//! C API of `dyndiag-embed`, the module-side core of the parallel model. The header is
//! `include/dyndiag.h`, generated from this file by cbindgen (configuration: `cbindgen.toml`);
//! `tests/header.rs` fails when the committed header differs from what cbindgen generates, and
//! `tests/c_api.rs` compiles and runs a C program against it.
//!
//! Every function checks its pointers and lengths and returns an error code rather than aborting; no
//! panic can cross the boundary (all indexing is checked before use, and `Core` never panics on
//! validated images).
//!
//! The doc comments of the items below are the header's documentation: cbindgen copies them into it.

#![deny(unsafe_op_in_unsafe_fn)]

use std::ffi::c_char;

use dyndiag_embed::{Core, Error, Image, Layout};

/// A core: the module image (copied), its layout and the link states. Opaque to C; created by
/// `dd_core_new` and freed by `dd_core_free`.
pub struct DdCore {
    image: Box<[u64]>,
    layout: Layout,
    state: Box<[u64]>,
}

/// Success.
pub const DD_OK: i32 = 0;
/// A null pointer where one is not allowed.
pub const DD_ERR_NULL: i32 = -1;
/// Not a module image, or an unsupported version.
pub const DD_ERR_IMAGE: i32 = -2;
/// The image is shorter or longer than it says.
pub const DD_ERR_TRUNCATED: i32 = -3;
/// Dimensions out of range.
pub const DD_ERR_DIMENSIONS: i32 = -4;
/// A slot names a link that does not exist.
pub const DD_ERR_LINK: i32 = -5;
/// Edge index out of range.
pub const DD_ERR_EXCHANGE: i32 = -6;
/// Wrong number of words (not the edge's number of slots, or more than `DD_MAX_SLOTS`).
pub const DD_ERR_LENGTH: i32 = -7;
/// The output buffers of `dd_core_send` overlap.
pub const DD_ERR_OVERLAP: i32 = -8;

/// The most slots one exchange may carry through this API (its buffers live on the stack).
pub const DD_MAX_SLOTS: usize = 256;

fn code(e: Error) -> i32 {
    match e {
        Error::NotAnImage => DD_ERR_IMAGE,
        Error::Truncated => DD_ERR_TRUNCATED,
        Error::Dimensions => DD_ERR_DIMENSIONS,
        Error::BadLink => DD_ERR_LINK,
        Error::BadExchange => DD_ERR_EXCHANGE,
        Error::BadLength => DD_ERR_LENGTH,
    }
}

impl DdCore {
    fn image(&self) -> Image<'_> {
        Image::with_layout(&self.image, self.layout).expect("own image")
    }
    fn with_core<T>(&mut self, f: impl FnOnce(&mut Core<'_, '_>) -> T) -> T {
        let image = Image::with_layout(&self.image, self.layout).expect("own image");
        let mut core = Core::resume(image, &mut self.state).expect("own state");
        f(&mut core)
    }
}

/// Creates a core from a module image of `len` words (the words are copied, so the caller may free or
/// reuse `image` afterwards). On success returns the core and, if `error` is not NULL, stores `DD_OK`
/// there; on error returns NULL and, if `error` is not NULL, stores the error code there.
///
/// # Safety
/// `image` must be NULL or point to `len` readable words; `error` must be NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dd_core_new(image: *const u64, len: usize, error: *mut i32) -> *mut DdCore {
    let set = |c: i32| {
        if !error.is_null() {
            // SAFETY: the caller passes a writable pointer or null.
            unsafe { *error = c };
        }
    };
    if image.is_null() {
        set(DD_ERR_NULL);
        return std::ptr::null_mut();
    }
    // SAFETY: the caller guarantees `len` readable words at `image`.
    let words: Box<[u64]> = unsafe { std::slice::from_raw_parts(image, len) }.into();
    let parsed = Image::parse(&words).map(|i| (i.layout(), i.state_words()));
    match parsed {
        Ok((layout, state_words)) => {
            set(DD_OK);
            Box::into_raw(Box::new(DdCore {
                image: words,
                layout,
                state: vec![0; state_words].into_boxed_slice(),
            }))
        }
        Err(e) => {
            set(code(e));
            std::ptr::null_mut()
        }
    }
}

/// Frees a core (NULL is allowed and does nothing).
///
/// # Safety
/// `core` must be NULL or a pointer returned by `dd_core_new` and not yet freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dd_core_free(core: *mut DdCore) {
    if !core.is_null() {
        // SAFETY: the pointer came from Box::into_raw in dd_core_new.
        drop(unsafe { Box::from_raw(core) });
    }
}

/// # Safety
/// `core` must be null or a live core.
unsafe fn get<'a>(core: *const DdCore) -> Option<&'a DdCore> {
    // SAFETY: the caller passes null or a live core.
    unsafe { core.as_ref() }
}

/// The number of in-edges (numbered 0 to `dd_core_ins(core) - 1` in the image's order), or
/// `DD_ERR_NULL` if `core` is NULL.
///
/// # Safety
/// `core` must be NULL or a live core.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dd_core_ins(core: *const DdCore) -> i64 {
    // SAFETY: see above.
    unsafe { get(core) }.map_or(DD_ERR_NULL as i64, |c| c.image().ins() as i64)
}

/// The number of out-edges (numbered 0 to `dd_core_outs(core) - 1` in the image's order), or
/// `DD_ERR_NULL` if `core` is NULL.
///
/// # Safety
/// `core` must be NULL or a live core.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dd_core_outs(core: *const DdCore) -> i64 {
    // SAFETY: see above.
    unsafe { get(core) }.map_or(DD_ERR_NULL as i64, |c| c.image().outs() as i64)
}

/// The number of slots of in-edge `in_edge` (the words a message on it carries), or a negative error
/// code (`DD_ERR_NULL`, or `DD_ERR_EXCHANGE` if the edge does not exist).
///
/// # Safety
/// `core` must be NULL or a live core.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dd_core_in_slots(core: *const DdCore, in_edge: usize) -> i64 {
    // SAFETY: see above.
    let Some(c) = (unsafe { get(core) }) else {
        return DD_ERR_NULL as i64;
    };
    c.image()
        .in_slots(in_edge)
        .map_or_else(|err| code(err) as i64, |s| s.len() as i64)
}

/// The number of slots of out-edge `out_edge` (the words a message on it carries), or a negative error
/// code (`DD_ERR_NULL`, or `DD_ERR_EXCHANGE` if the edge does not exist).
///
/// # Safety
/// `core` must be NULL or a live core.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dd_core_out_slots(core: *const DdCore, out_edge: usize) -> i64 {
    // SAFETY: see above.
    let Some(c) = (unsafe { get(core) }) else {
        return DD_ERR_NULL as i64;
    };
    c.image()
        .out_slots(out_edge)
        .map_or_else(|err| code(err) as i64, |s| s.len() as i64)
}

/// A message arrived on in-edge `in_edge` with `n` test words (one per slot) and `n` reset markers
/// (0 or 1 each; any non-zero value counts as 1). `n` must be the edge's number of slots, at most
/// `DD_MAX_SLOTS`. Returns `DD_OK` or a negative error code, in which case the core is unchanged.
///
/// # Safety
/// `core` must be NULL or a live core; unless `n` is 0, `words` and `resets` must point to `n`
/// readable elements each (they are only read).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dd_core_receive(
    core: *mut DdCore,
    in_edge: usize,
    words: *const u64,
    resets: *const u8,
    n: usize,
) -> i32 {
    // SAFETY: the caller passes null or a live core.
    let Some(c) = (unsafe { core.as_mut() }) else {
        return DD_ERR_NULL;
    };
    if (words.is_null() || resets.is_null()) && n > 0 {
        return DD_ERR_NULL;
    }
    if n > DD_MAX_SLOTS {
        return code(Error::BadLength);
    }
    let (w, r): (&[u64], &[u8]) = if n == 0 {
        (&[], &[])
    } else {
        // SAFETY: the caller guarantees `n` readable elements at each pointer.
        unsafe {
            (
                std::slice::from_raw_parts(words, n),
                std::slice::from_raw_parts(resets, n),
            )
        }
    };
    let mut flags = [false; DD_MAX_SLOTS];
    for (f, &b) in flags.iter_mut().zip(r) {
        *f = b != 0;
    }
    c.with_core(|core| core.receive(in_edge, w, &flags[..n]))
        .map_or_else(code, |()| DD_OK)
}

/// Stores in `words` and `resets` the `n` test words (one per slot) and reset markers (0 or 1) to
/// attach to a message on out-edge `out_edge`, and clears the markers it passes on. `n` must be the
/// edge's number of slots, at most `DD_MAX_SLOTS`. Returns `DD_OK` or a negative error code, in which
/// case neither the core nor the buffers are changed.
///
/// Both buffers are outputs only: their previous contents are never read, so they may be the buffers
/// last given to `dd_core_receive`. They must not overlap each other (each holds its own result):
/// overlapping buffers are refused with `DD_ERR_OVERLAP`.
///
/// # Safety
/// `core` must be NULL or a live core; unless `n` is 0, `words` and `resets` must point to `n`
/// writable elements each.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dd_core_send(
    core: *mut DdCore,
    out_edge: usize,
    words: *mut u64,
    resets: *mut u8,
    n: usize,
) -> i32 {
    // SAFETY: the caller passes null or a live core.
    let Some(c) = (unsafe { core.as_mut() }) else {
        return DD_ERR_NULL;
    };
    if (words.is_null() || resets.is_null()) && n > 0 {
        return DD_ERR_NULL;
    }
    if n > DD_MAX_SLOTS {
        return code(Error::BadLength);
    }
    // Checked before the core passes on (and so clears) any marker; `n * 8` cannot overflow.
    if n > 0 && overlap(words.addr(), n * size_of::<u64>(), resets.addr(), n) {
        return DD_ERR_OVERLAP;
    }
    let mut w = [0u64; DD_MAX_SLOTS];
    let mut flags = [false; DD_MAX_SLOTS];
    let result = c.with_core(|core| core.send(out_edge, &mut w[..n], &mut flags[..n]));
    if let Err(err) = result {
        return code(err);
    }
    if n > 0 {
        // SAFETY: the caller guarantees `n` writable elements at each pointer.
        let (wo, ro) = unsafe {
            (
                std::slice::from_raw_parts_mut(words, n),
                std::slice::from_raw_parts_mut(resets, n),
            )
        };
        wo.copy_from_slice(&w[..n]);
        for (o, &f) in ro.iter_mut().zip(&flags[..n]) {
            *o = u8::from(f);
        }
    }
    DD_OK
}

/// Whether the `a_len` bytes at address `a` and the `b_len` bytes at address `b` share a byte.
fn overlap(a: usize, a_len: usize, b: usize, b_len: usize) -> bool {
    a < b.saturating_add(b_len) && b < a.saturating_add(a_len)
}

/// Zeroes every link state (the state of a core just created). Returns `DD_OK` or `DD_ERR_NULL`.
///
/// # Safety
/// `core` must be NULL or a live core.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dd_core_clear(core: *mut DdCore) -> i32 {
    // SAFETY: the caller passes null or a live core.
    let Some(c) = (unsafe { core.as_mut() }) else {
        return DD_ERR_NULL;
    };
    c.state.iter_mut().for_each(|x| *x = 0);
    DD_OK
}

/// A short English description of an error code: a static, NUL-terminated string that must not be
/// freed ("unknown error" for a code that is none of the `DD_ERR_*` codes).
#[unsafe(no_mangle)]
pub extern "C" fn dd_strerror(code: i32) -> *const c_char {
    let s: &'static [u8] = match code {
        DD_OK => b"ok\0",
        DD_ERR_NULL => b"null pointer\0",
        DD_ERR_IMAGE => b"not a module image\0",
        DD_ERR_TRUNCATED => b"image truncated or too long\0",
        DD_ERR_DIMENSIONS => b"dimensions out of range\0",
        DD_ERR_LINK => b"slot names a link that does not exist\0",
        DD_ERR_EXCHANGE => b"exchange index out of range\0",
        DD_ERR_LENGTH => b"wrong number of words\0",
        DD_ERR_OVERLAP => b"output buffers overlap\0",
        _ => b"unknown error\0",
    };
    s.as_ptr().cast()
}
