//! `dd_core_send`'s output buffers: they are only written, and overlapping ones are refused with
//! `DD_ERR_OVERLAP` before anything changes (the core's markers included), since each must hold its
//! own result.

use dyndiag_embed::{Core, Image};
use dyndiag_embed_c::{
    DD_ERR_OVERLAP, DD_OK, dd_core_free, dd_core_new, dd_core_out_slots, dd_core_outs, dd_core_receive,
    dd_core_send, dd_strerror,
};

mod common;

#[test]
fn overlapping_output_buffers_are_refused_and_change_nothing() {
    let words = common::kf_image();
    let image = Image::parse(&words).unwrap();
    let mut state = vec![0; image.state_words()];
    let mut rust = Core::new(image, &mut state).unwrap();
    let mut err = 0;
    // SAFETY: `words` holds `len` words; `err` is writable.
    let core = unsafe { dd_core_new(words.as_ptr(), words.len(), &mut err) };
    assert!(!core.is_null(), "dd_core_new: {err}");

    // Every in-edge delivers a message with every reset marker set, so that sends pass markers on
    // (and clear them): a refused send that cleared them would show in the first accepted one.
    for e in 0..image.ins() {
        let n = image.in_slots(e).unwrap().len();
        let w: Vec<u64> = (0..n as u64).map(|k| k + 1).collect();
        let r = vec![1u8; n];
        rust.receive(e, &w, &vec![true; n]).unwrap();
        // SAFETY: live core; `n` readable elements each.
        assert_eq!(
            unsafe { dd_core_receive(core, e, w.as_ptr(), r.as_ptr(), n) },
            DD_OK
        );
    }
    // SAFETY: live core.
    let outs = unsafe { dd_core_outs(core) } as usize;
    let mut checked = 0;
    for e in 0..outs {
        // SAFETY: live core.
        let n = unsafe { dd_core_out_slots(core, e) } as usize;
        if n == 0 {
            continue;
        }
        let (mut want_w, mut want_r) = (vec![0; n], vec![false; n]);
        rust.send(e, &mut want_w, &mut want_r).unwrap();
        assert!(want_r.iter().any(|&r| r), "out-edge {e} passes a marker on");

        // One allocation, with room for both buffers side by side; 0xAA marks untouched bytes.
        let mut buf = vec![0xAAAA_AAAA_AAAA_AAAAu64; 2 * n + 2];
        let base = buf.as_mut_ptr();
        let bytes = base.cast::<u8>();
        let word_bytes = 8 * n;
        // (words, resets): same start; resets over the last byte of words; resets ending on the
        // first byte of words.
        // SAFETY: every offset stays inside `buf` (2n + 2 words).
        let overlapping = unsafe {
            [
                (base, bytes),
                (base, bytes.add(word_bytes - 1)),
                (base.add(1), bytes.add(9 - n)),
            ]
        };
        for (k, (w, r)) in overlapping.into_iter().enumerate() {
            // SAFETY: live core; both pointers have `n` writable elements inside `buf`.
            let rc = unsafe { dd_core_send(core, e, w, r, n) };
            assert_eq!(rc, DD_ERR_OVERLAP, "out-edge {e}, case {k}");
            assert!(
                buf.iter().all(|&x| x == 0xAAAA_AAAA_AAAA_AAAA),
                "case {k} wrote into the buffers"
            );
        }
        // Adjacent but disjoint buffers (resets right after the last word) are fine, and the send
        // answers what the Rust core does: the refused calls changed no marker.
        // SAFETY: `word_bytes + n` bytes fit in `buf`.
        let resets = unsafe { bytes.add(word_bytes) };
        // SAFETY: live core; `n` writable elements each, disjoint.
        assert_eq!(unsafe { dd_core_send(core, e, base, resets, n) }, DD_OK);
        let got_r: Vec<bool> = (0..n).map(|k| buf_byte(&buf, word_bytes + k) != 0).collect();
        assert_eq!(&buf[..n], &want_w[..], "out-edge {e}: words");
        assert_eq!(got_r, want_r, "out-edge {e}: markers");
        checked += 1;
    }
    assert!(checked > 0, "the image has an out-edge with slots");
    // SAFETY: live core, freed once.
    unsafe { dd_core_free(core) };
}

#[test]
fn overlap_has_its_own_description() {
    // SAFETY: dd_strerror returns a static NUL-terminated string.
    let s = unsafe { std::ffi::CStr::from_ptr(dd_strerror(DD_ERR_OVERLAP)) };
    assert_eq!(s.to_str().unwrap(), "output buffers overlap");
}

fn buf_byte(buf: &[u64], i: usize) -> u8 {
    buf[i / 8].to_ne_bytes()[i % 8]
}
