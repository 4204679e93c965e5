//! The module-side core of the parallel model, for embedding in the software it diagnoses.
//!
//! A software module hosts one dynamic link of the parallel model per visit of a computational path
//! (`docs/parallel-model.md`). On every exchange it receives, it updates the links that the exchange
//! feeds (`x ← f x + g w`); on every exchange it sends, it attaches the words of the links that feed the
//! receiver (`w = h x`). This crate does exactly that and nothing else:
//!
//! - `no_std`, no allocation: the module's configuration is a *module image* (a `&[u64]` produced by
//!   the tool from the synthesised model, see `dyndiag-live`), the link states live in a caller-provided
//!   `&mut [u64]` (one word per link);
//! - O(d) word operations per link per exchange (`d ≤ 64` rows of one `u64` each, parity by popcount).
//!
//! # Module image (format version 1)
//! All entries are `u64`. Links are indexed locally `0..links`; exchanges are indexed locally: in-edges
//! `0..ins` and out-edges `0..outs`, in the order the image lists them (the diagnostic tool is an ordinary
//! peer: an input module has an in-edge from it, an output module an out-edge to it).
//!
//! ```text
//! [0] MAGIC   [1] VERSION   [2] d   [3] q   [4] links   [5] ins   [6] outs
//! (ins + outs) × offset of the exchange's table entry below (word index into the image)
//! links × { f: d rows, g: d rows (masks over q bits), h: q rows (masks over d bits) }
//! ins  × { slots, then `slots` local link indices }   the links an incoming exchange updates, in slot order
//! outs × { slots, then `slots` local link indices }   the links whose words an outgoing exchange carries
//! ```
//!
//! Reference: the session table of `docs/parallel-model.md` ("Chains and sessions"); each slot of an exchange is one session
//! of one chain.

#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

/// First word of every module image.
pub const MAGIC: u64 = 0x6479_6e64_6961_6731; // "dyndiag1"
/// The image format version this crate reads.
pub const VERSION: u64 = 1;
const HEADER: usize = 7;

/// Why an image or a call was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// The image does not start with [`MAGIC`] and [`VERSION`].
    NotAnImage,
    /// The image is shorter than its header says, or has trailing words.
    Truncated,
    /// A dimension is out of range (`1 ≤ q ≤ d ≤ 64`).
    Dimensions,
    /// A slot names a link that does not exist.
    BadLink,
    /// An exchange index out of range.
    BadExchange,
    /// A buffer of the wrong length (state, words or resets).
    BadLength,
}

/// The layout of a validated image: what [`Image::parse`] learnt, without the borrow, so that an owner
/// of the words can rebuild the [`Image`] in O(1) ([`Image::with_layout`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    d: usize,
    q: usize,
    links: usize,
    ins: usize,
    outs: usize,
    link_base: usize,
    len: usize,
}

/// A validated module image: read-only configuration, shared by reference.
#[derive(Clone, Copy, Debug)]
pub struct Image<'a> {
    words: &'a [u64],
    layout: Layout,
}

impl<'a> Image<'a> {
    /// Validate `words` as a module image. O(size of the image). Never panics.
    pub fn parse(words: &'a [u64]) -> Result<Self, Error> {
        if words.len() < HEADER || words[0] != MAGIC || words[1] != VERSION {
            return Err(Error::NotAnImage);
        }
        let get = |i: usize| usize::try_from(words[i]).map_err(|_| Error::Dimensions);
        let (d, q, links, ins, outs) = (get(2)?, get(3)?, get(4)?, get(5)?, get(6)?);
        if q == 0 || q > d || d > 64 {
            return Err(Error::Dimensions);
        }
        let per_link = 2 * d + q;
        let exchanges = ins.checked_add(outs).ok_or(Error::Truncated)?;
        let link_base = HEADER.checked_add(exchanges).ok_or(Error::Truncated)?;
        let table = links
            .checked_mul(per_link)
            .and_then(|x| x.checked_add(link_base))
            .ok_or(Error::Truncated)?;
        if table > words.len() {
            return Err(Error::Truncated);
        }
        let mut at = table;
        for k in 0..exchanges {
            if words[HEADER + k] != at as u64 {
                return Err(Error::Truncated);
            }
            let slots =
                usize::try_from(*words.get(at).ok_or(Error::Truncated)?).map_err(|_| Error::Truncated)?;
            let list = words
                .get(at + 1..)
                .and_then(|w| w.get(..slots))
                .ok_or(Error::Truncated)?;
            if list.iter().any(|&l| l >= links as u64) {
                return Err(Error::BadLink);
            }
            at += 1 + slots;
        }
        if at != words.len() {
            return Err(Error::Truncated);
        }
        let masks_ok = (0..links).all(|l| {
            let base = link_base + l * per_link;
            let dmask = if d == 64 { !0 } else { (1u64 << d) - 1 };
            let qmask = if q == 64 { !0 } else { (1u64 << q) - 1 };
            words[base..base + d].iter().all(|&r| r & !dmask == 0)
                && words[base + d..base + 2 * d].iter().all(|&r| r & !qmask == 0)
                && words[base + 2 * d..base + per_link]
                    .iter()
                    .all(|&r| r & !dmask == 0)
        });
        if !masks_ok {
            return Err(Error::Dimensions);
        }
        Ok(Image {
            words,
            layout: Layout {
                d,
                q,
                links,
                ins,
                outs,
                link_base,
                len: words.len(),
            },
        })
    }

    /// The layout, to rebuild the image later with [`Image::with_layout`].
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// Rebuild an image from words already validated by [`Image::parse`] and their layout, in O(1).
    /// Returns `None` if `words` is not as long as the image the layout came from. The words must be the
    /// ones that were validated, unchanged (an owner of the image keeps them): other contents may make
    /// later calls panic on an out-of-range index.
    pub fn with_layout(words: &'a [u64], layout: Layout) -> Option<Self> {
        (words.len() == layout.len).then_some(Image { words, layout })
    }

    /// State dimension `d` of every link.
    pub fn state_dim(&self) -> usize {
        self.layout.d
    }
    /// Word length `q = p`.
    pub fn word_bits(&self) -> usize {
        self.layout.q
    }
    /// Number of links hosted.
    pub fn links(&self) -> usize {
        self.layout.links
    }
    /// The length of the state buffer a [`Core`] needs: one word per link, plus one bit per link (in
    /// words) for the reset markers being passed on.
    pub fn state_words(&self) -> usize {
        self.layout.links + self.layout.links.div_ceil(64)
    }
    /// Number of incoming exchanges.
    pub fn ins(&self) -> usize {
        self.layout.ins
    }
    /// Number of outgoing exchanges.
    pub fn outs(&self) -> usize {
        self.layout.outs
    }

    fn link(&self, l: usize) -> (&[u64], &[u64], &[u64]) {
        let base = self.layout.link_base + l * (2 * self.layout.d + self.layout.q);
        let w = &self.words[base..base + 2 * self.layout.d + self.layout.q];
        (
            &w[..self.layout.d],
            &w[self.layout.d..2 * self.layout.d],
            &w[2 * self.layout.d..],
        )
    }

    /// The slot list of table entry `k` (in-edges first, then out-edges). O(1).
    fn table_entry(&self, k: usize) -> &[u64] {
        let at = self.words[HEADER + k] as usize;
        let slots = self.words[at] as usize;
        &self.words[at + 1..at + 1 + slots]
    }

    /// The links updated by in-edge `e`, in slot order.
    pub fn in_slots(&self, e: usize) -> Result<&[u64], Error> {
        if e >= self.layout.ins {
            return Err(Error::BadExchange);
        }
        Ok(self.table_entry(e))
    }

    /// The links whose words out-edge `e` carries, in slot order.
    pub fn out_slots(&self, e: usize) -> Result<&[u64], Error> {
        if e >= self.layout.outs {
            return Err(Error::BadExchange);
        }
        Ok(self.table_entry(self.layout.ins + e))
    }
}

/// `y = M x` over GF(2) for a matrix given as row masks: bit `r` of the result is the parity of
/// `rows[r] & x`. O(rows) word operations.
#[inline]
pub fn apply(rows: &[u64], x: u64) -> u64 {
    let mut y = 0u64;
    for (r, &row) in rows.iter().enumerate() {
        y |= u64::from((row & x).count_ones() & 1) << r;
    }
    y
}

/// The links of one module: an image and the states of its links.
#[derive(Debug)]
pub struct Core<'a, 's> {
    image: Image<'a>,
    state: &'s mut [u64],
}

impl<'a, 's> Core<'a, 's> {
    /// A core over a validated image, with `state` (of [`Image::state_words`] words) set to zero.
    pub fn new(image: Image<'a>, state: &'s mut [u64]) -> Result<Self, Error> {
        if state.len() != image.state_words() {
            return Err(Error::BadLength);
        }
        state.iter_mut().for_each(|x| *x = 0);
        Ok(Core { image, state })
    }

    /// The image.
    pub fn image(&self) -> &Image<'a> {
        &self.image
    }

    /// The link states (bit `b` of word `l` is bit `b` of link `l`'s state).
    pub fn state(&self) -> &[u64] {
        &self.state[..self.image.layout.links]
    }

    /// Rebuild a core over a state buffer that already holds states (no reset), in O(1).
    pub fn resume(image: Image<'a>, state: &'s mut [u64]) -> Result<Self, Error> {
        if state.len() != image.state_words() {
            return Err(Error::BadLength);
        }
        Ok(Core { image, state })
    }

    fn marker(&self, l: usize) -> bool {
        let links = self.image.layout.links;
        self.state[links + l / 64] >> (l % 64) & 1 == 1
    }

    fn set_marker(&mut self, l: usize, on: bool) {
        let links = self.image.layout.links;
        let w = &mut self.state[links + l / 64];
        *w = (*w & !(1u64 << (l % 64))) | (u64::from(on) << (l % 64));
    }

    /// Zero link `l` (a test starts for it but no word arrived: the lost exchange of the model leaves a
    /// zero state untouched).
    pub fn zero(&mut self, l: usize) -> Result<(), Error> {
        if l >= self.image.layout.links {
            return Err(Error::BadLink);
        }
        self.state[l] = 0;
        self.set_marker(l, false);
        Ok(())
    }

    /// Zero every link (a fresh start).
    pub fn clear(&mut self) {
        self.state.iter_mut().for_each(|x| *x = 0);
    }

    /// An exchange arrived on in-edge `e` carrying `words` (one per slot); `resets[k]` is true if slot
    /// `k` carries the reset marker: the link is zeroed before the update (so that a test starts from the
    /// zero state) and the marker is passed on with the link's next outgoing word. Applies
    /// `x ← f x + g w` to the slot's link.
    ///
    /// Complexity: O(slots · d) word operations; no allocation.
    pub fn receive(&mut self, e: usize, words: &[u64], resets: &[bool]) -> Result<(), Error> {
        let image = self.image;
        let slots = image.in_slots(e)?;
        if words.len() != slots.len() || resets.len() != slots.len() {
            return Err(Error::BadLength);
        }
        for ((&l, &w), &reset) in slots.iter().zip(words).zip(resets) {
            let l = l as usize;
            let (f, g, _) = image.link(l);
            let x = if reset { 0 } else { self.state[l] };
            self.state[l] = apply(f, x) ^ apply(g, w);
            self.set_marker(l, reset);
        }
        Ok(())
    }

    /// The words out-edge `e` carries (`w = h x` of each slot's link) into `out`, and the reset markers
    /// they pass on into `resets` (each link's marker is cleared once passed on).
    ///
    /// Complexity: O(slots · q) word operations; no allocation.
    pub fn send(&mut self, e: usize, out: &mut [u64], resets: &mut [bool]) -> Result<(), Error> {
        let image = self.image;
        let slots = image.out_slots(e)?;
        if out.len() != slots.len() || resets.len() != slots.len() {
            return Err(Error::BadLength);
        }
        for ((o, r), &l) in out.iter_mut().zip(resets.iter_mut()).zip(slots) {
            let l = l as usize;
            let (_, _, h) = image.link(l);
            *o = apply(h, self.state[l]);
            *r = self.marker(l);
            self.set_marker(l, false);
        }
        Ok(())
    }
}
