//! Liu's multiple minimum degree ordering (`GENMMD`), as SuperLU ships it (`mmd.c`, the
//! routines `genmmd_`, `slu_mmdint_`, `slu_mmdelm_`, `slu_mmdupd_` and `slu_mmdnum_`), with
//! the tolerance `delta = 0` SuperLU's `get_perm_c` passes.
//!
//! J. W. H. Liu, "Modification of the minimum-degree algorithm by multiple elimination",
//! ACM Trans. Math. Software 11 (1985) 141-153. SuperLU: Copyright (c) 2003, The Regents
//! of the University of California, through Lawrence Berkeley National Laboratory (BSD
//! licence); the Fortran original is Liu's, translated to C by `f2c`.
//!
//! This is a line-by-line port made 0-based and without `goto`s: every list is walked,
//! every tie broken and every marker set in the same order as the C code, so the ordering
//! is the same permutation SuperLU computes (the package's tests compare it with SciPy's
//! `spilu(..., permc_spec="MMD_AT_PLUS_A").perm_c`). The C code keeps several meanings in
//! its integer vectors (`DFORW`/`INVP` is a degree-list link, a neighbour count, an
//! elimination number or a representative, told apart by sign; `DBAKW`/`PERM` is a link,
//! a degree, `0` for "update me" or `-MAXINT` for "no update"); here each node has a
//! [`Status`] and the values live in their own vectors.
//!
//! The quotient graph lives in one vector of [`Slot`]s, as in the C code: node `v`'s
//! storage is `adj[xadj[v]..xadj[v + 1]]`, a list ended by [`END`] or by the end of the
//! storage, where a link (an eliminated node's storage taken over by a new element)
//! continues the list in another node's storage.

/// A node number (SuperLU's `int`: the caller checks that `n` and the storage fit).
pub(super) type Ix = u32;

/// No node.
const NONE: Ix = Ix::MAX;

/// SuperLU's `maxint` (`2^31 - 1`): the marker of nodes never to be marked again, and the
/// bound at which the tags are reset (as in the C code, so that the markers agree).
const MAXINT: Ix = 2_147_483_647;

/// A slot of the quotient graph's storage: a node `v` is stored as `v + 1`, the end of a
/// list as `0` ([`END`]), a link to node `v`'s storage as `-(v + 1)` (the C code's 1-based
/// values, read through [`slot`]).
type Slot = i32;

/// The end of a list in its storage.
const END: Slot = 0;

/// What a slot holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Entry {
    /// A neighbour.
    Node(Ix),
    /// The list continues in this node's storage.
    Link(Ix),
    /// The list ends here.
    End,
}

/// Reads a slot.
#[inline]
fn slot(s: Slot) -> Entry {
    match s {
        0 => Entry::End,
        s if s > 0 => Entry::Node((s - 1) as Ix),
        s => Entry::Link((-s - 1) as Ix),
    }
}

/// A slot holding node `v`.
#[inline]
fn node_slot(v: Ix) -> Slot {
    v as Slot + 1
}

/// A slot linking to node `v`'s storage.
#[inline]
fn link_slot(v: Ix) -> Slot {
    -(v as Slot) - 1
}

/// The state of a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Status {
    /// In the degree list of its degree (`DBAKW` a link or `-deg`).
    Listed,
    /// Reachable from a new element, waiting for a degree update (`DBAKW = 0`).
    Update,
    /// Outmatched by an indistinguishable neighbour during the update: left out of the
    /// degree lists until it is reached again (`DBAKW = -MAXINT`, `DFORW > 0`).
    Outmatched,
    /// Merged into the supernode of `rep[v]` (`DFORW = -rep`, `QSIZE = 0`).
    Merged,
    /// Eliminated: an element of the quotient graph (`DFORW = -num`).
    Eliminated,
}

/// The working state of the ordering. Node-indexed vectors hold [`Ix`] values and are
/// indexed through [`u`].
struct Mmd {
    n: Ix,
    /// Start of each node's storage in `adj` (`n + 1` entries).
    xadj: Vec<Ix>,
    /// The quotient graph's storage.
    adj: Vec<Slot>,
    /// First node of the degree list of each degree (the C code's external degree + 1,
    /// from 1 to `n`), [`NONE`] for an empty list.
    dhead: Vec<Ix>,
    /// Next and previous node in a degree list ([`NONE`]: none; a node without a previous
    /// one is the head of the list `deg`).
    next: Vec<Ix>,
    prev: Vec<Ix>,
    deg: Vec<Ix>,
    status: Vec<Status>,
    /// Neighbours after the purge, plus 1 (`Update` and `Outmatched` nodes).
    count: Vec<Ix>,
    /// Representative of a `Merged` node; position (elimination number) of an
    /// `Eliminated` one.
    label: Vec<Ix>,
    /// Size of each supernode (0 once merged).
    qsize: Vec<Ix>,
    /// Temporary linked lists (new elements; eliminated neighbours; nodes to update).
    llist: Vec<Ix>,
    marker: Vec<Ix>,
}

/// A node number or storage position as an index.
#[inline(always)]
fn u(v: Ix) -> usize {
    v as usize
}

impl Mmd {
    /// `MMDINT`: supernodes of size 1, the degree lists by initial degree (each node put
    /// at the head of its list, in increasing order).
    fn new(n: Ix, xadj: Vec<Ix>, adj: Vec<Slot>) -> Self {
        let nn = u(n);
        let mut m = Mmd {
            n,
            xadj,
            adj,
            dhead: vec![NONE; nn + 2],
            next: vec![NONE; nn],
            prev: vec![NONE; nn],
            deg: vec![0; nn],
            status: vec![Status::Listed; nn],
            count: vec![0; nn],
            label: vec![0; nn],
            qsize: vec![1; nn],
            llist: vec![NONE; nn],
            marker: vec![0; nn],
        };
        for v in 0..n {
            let d = m.xadj[u(v) + 1] - m.xadj[u(v)] + 1;
            m.push(v, d);
        }
        m
    }

    /// Puts `v` at the head of the degree list `d`.
    #[inline]
    fn push(&mut self, v: Ix, d: Ix) {
        let first = self.dhead[u(d)];
        self.next[u(v)] = first;
        self.prev[u(v)] = NONE;
        self.deg[u(v)] = d;
        self.status[u(v)] = Status::Listed;
        if first != NONE {
            self.prev[u(first)] = v;
        }
        self.dhead[u(d)] = v;
    }

    /// Takes `v` out of its degree list.
    #[inline]
    fn unlink(&mut self, v: Ix) {
        let (nx, pv) = (self.next[u(v)], self.prev[u(v)]);
        if nx != NONE {
            self.prev[u(nx)] = pv;
        }
        if pv != NONE {
            self.next[u(pv)] = nx;
        } else {
            self.dhead[u(self.deg[u(v)])] = nx;
        }
    }

    /// An eliminated or merged node (`DFORW < 0`).
    #[inline]
    fn gone(&self, v: Ix) -> bool {
        matches!(self.status[u(v)], Status::Eliminated | Status::Merged)
    }

    /// The tags start again at 1: every marker below `MAXINT` is cleared.
    fn reset_markers(&mut self) {
        for m in &mut self.marker {
            if *m < MAXINT {
                *m = 0;
            }
        }
    }

    /// The storage range of node `v`.
    #[inline]
    fn storage(&self, v: Ix) -> (usize, usize) {
        (u(self.xadj[u(v)]), u(self.xadj[u(v) + 1]))
    }

    /// `MMDELM`: eliminates `mdnode`, forms its element (the reachable set, written over
    /// its own storage and, when that is full, over the storage of the elements it
    /// absorbs), takes the reachable nodes out of the degree lists, purges their lists and
    /// merges those left without other neighbours into `mdnode`.
    fn eliminate(&mut self, mdnode: Ix, tag: Ix) {
        self.marker[u(mdnode)] = tag;
        let (istrt, istop) = self.storage(mdnode);
        // the eliminated neighbours (chained through llist) and the uneliminated ones
        // (compacted at the front of mdnode's storage)
        let mut elmnt = NONE;
        let mut rloc = istrt;
        let mut rlmt = istop - 1;
        for i in istrt..istop {
            let nabor = match slot(self.adj[i]) {
                Entry::Node(v) => v,
                Entry::End | Entry::Link(_) => break,
            };
            if self.marker[u(nabor)] >= tag {
                continue;
            }
            self.marker[u(nabor)] = tag;
            if self.gone(nabor) {
                self.llist[u(nabor)] = elmnt;
                elmnt = nabor;
            } else {
                self.adj[rloc] = node_slot(nabor);
                rloc += 1;
            }
        }
        // merge with the nodes reachable through the eliminated neighbours
        while elmnt != NONE {
            self.adj[rlmt] = link_slot(elmnt);
            let mut link = elmnt;
            'walk: loop {
                let (jstrt, jstop) = self.storage(link);
                for j in jstrt..jstop {
                    let node = match slot(self.adj[j]) {
                        Entry::Node(v) => v,
                        Entry::Link(l) => {
                            link = l;
                            continue 'walk;
                        }
                        Entry::End => break 'walk,
                    };
                    if self.marker[u(node)] >= tag || self.gone(node) {
                        continue;
                    }
                    self.marker[u(node)] = tag;
                    // use the storage of the eliminated nodes when mdnode's is full
                    while rloc >= rlmt {
                        let Entry::Link(l) = slot(self.adj[rlmt]) else {
                            unreachable!("minimum degree: element storage without a link");
                        };
                        (rloc, rlmt) = self.storage(l);
                        rlmt -= 1;
                    }
                    self.adj[rloc] = node_slot(node);
                    rloc += 1;
                }
                break;
            }
            elmnt = self.llist[u(elmnt)];
        }
        if rloc <= rlmt {
            self.adj[rloc] = END;
        }
        // for each node of the reachable set
        let mut link = mdnode;
        'reach: loop {
            let (istrt, istop) = self.storage(link);
            for i in istrt..istop {
                let rnode = match slot(self.adj[i]) {
                    Entry::Node(v) => v,
                    Entry::Link(l) => {
                        link = l;
                        continue 'reach;
                    }
                    Entry::End => break 'reach,
                };
                if self.status[u(rnode)] == Status::Listed {
                    self.unlink(rnode);
                }
                // purge the inactive quotient neighbours of rnode
                let (jstrt, jstop) = self.storage(rnode);
                let mut xqnbr = jstrt;
                for j in jstrt..jstop {
                    let nabor = match slot(self.adj[j]) {
                        Entry::Node(v) => v,
                        Entry::End | Entry::Link(_) => break,
                    };
                    if self.marker[u(nabor)] >= tag {
                        continue;
                    }
                    self.adj[xqnbr] = node_slot(nabor);
                    xqnbr += 1;
                }
                let nqnbrs = (xqnbr - jstrt) as Ix;
                let r = u(rnode);
                if nqnbrs == 0 {
                    // no active neighbour left: merge rnode with mdnode
                    self.qsize[u(mdnode)] += self.qsize[r];
                    self.qsize[r] = 0;
                    self.marker[r] = MAXINT;
                    self.status[r] = Status::Merged;
                    self.label[r] = mdnode;
                } else {
                    // flag rnode for a degree update, mdnode becomes its neighbour
                    self.status[r] = Status::Update;
                    self.count[r] = nqnbrs + 1;
                    self.adj[xqnbr] = node_slot(mdnode);
                    xqnbr += 1;
                    if xqnbr < jstop {
                        self.adj[xqnbr] = END;
                    }
                }
            }
            break;
        }
    }

    /// The total size of the nodes of element `e` (its list, links followed) not marked
    /// with `tag`, marking them.
    ///
    /// With `enode` (`MMDUPD`'s walk of the other element of a node `enode` with two
    /// neighbours), `enode` and merged nodes are skipped, and a node flagged for an
    /// update that is already marked is merged into `enode` when it has two neighbours too
    /// (indistinguishable) and outmatched otherwise.
    fn element_degree(&mut self, e: Ix, tag: Ix, enode: Option<Ix>) -> Ix {
        let mut deg = 0;
        let mut link = e;
        'walk: loop {
            let (jstrt, jstop) = self.storage(link);
            for j in jstrt..jstop {
                let node = match slot(self.adj[j]) {
                    Entry::Node(v) => v,
                    Entry::Link(l) => {
                        link = l;
                        continue 'walk;
                    }
                    Entry::End => break 'walk,
                };
                let v = u(node);
                let Some(enode) = enode else {
                    if self.marker[v] < tag {
                        self.marker[v] = tag;
                        deg += self.qsize[v];
                    }
                    continue;
                };
                if node == enode || self.qsize[v] == 0 {
                    continue;
                }
                if self.marker[v] < tag {
                    self.marker[v] = tag;
                    deg += self.qsize[v];
                } else if self.status[v] == Status::Update {
                    if self.count[v] == 2 {
                        // indistinguishable from enode: a new supernode
                        self.qsize[u(enode)] += self.qsize[v];
                        self.qsize[v] = 0;
                        self.marker[v] = MAXINT;
                        self.status[v] = Status::Merged;
                        self.label[v] = enode;
                    } else {
                        self.status[v] = Status::Outmatched;
                    }
                }
            }
            break;
        }
        deg
    }

    /// `MMDUPD`: the external degrees of the nodes of the new elements `ehead` (chained
    /// through `llist`), put back in the degree lists; `mdeg` is lowered to the smallest.
    fn update(&mut self, ehead: Ix, mdeg: &mut Ix, tag: &mut Ix) {
        let mdeg0 = *mdeg; // + delta, which is 0
        let mut elmnt = ehead;
        while elmnt != NONE {
            let mut mtag = *tag + mdeg0;
            if mtag >= MAXINT {
                *tag = 1;
                self.reset_markers();
                mtag = *tag + mdeg0;
            }
            // the nodes of elmnt needing an update, with two neighbours (q2) or more (qx),
            // and deg0, the size of the element
            let mut q2head = NONE;
            let mut qxhead = NONE;
            let mut deg0 = 0;
            let mut link = elmnt;
            'walk: loop {
                let (istrt, istop) = self.storage(link);
                for i in istrt..istop {
                    let enode = match slot(self.adj[i]) {
                        Entry::Node(v) => v,
                        Entry::Link(l) => {
                            link = l;
                            continue 'walk;
                        }
                        Entry::End => break 'walk,
                    };
                    let e = u(enode);
                    if self.qsize[e] == 0 {
                        continue;
                    }
                    deg0 += self.qsize[e];
                    self.marker[e] = mtag;
                    if self.status[e] != Status::Update {
                        continue;
                    }
                    if self.count[e] == 2 {
                        self.llist[e] = q2head;
                        q2head = enode;
                    } else {
                        self.llist[e] = qxhead;
                        qxhead = enode;
                    }
                }
                break;
            }
            for (head, two) in [(q2head, true), (qxhead, false)] {
                let mut enode = head;
                while enode != NONE {
                    let e = u(enode);
                    if self.status[e] != Status::Update {
                        enode = self.llist[e];
                        continue;
                    }
                    *tag += 1;
                    let mut deg = deg0;
                    if two {
                        // the other neighbour of enode
                        let istrt = u(self.xadj[e]);
                        let mut nabor = self.adj[istrt];
                        if nabor == node_slot(elmnt) {
                            nabor = self.adj[istrt + 1];
                        }
                        let Entry::Node(nabor) = slot(nabor) else {
                            unreachable!("minimum degree: a two-neighbour list without two");
                        };
                        if self.gone(nabor) {
                            deg += self.element_degree(nabor, *tag, Some(enode));
                        } else {
                            deg += self.qsize[u(nabor)];
                        }
                    } else {
                        // every unmarked neighbour, and the nodes of element neighbours
                        let (istrt, istop) = self.storage(enode);
                        for i in istrt..istop {
                            let nabor = match slot(self.adj[i]) {
                                Entry::Node(v) => v,
                                Entry::End | Entry::Link(_) => break,
                            };
                            if self.marker[u(nabor)] >= *tag {
                                continue;
                            }
                            self.marker[u(nabor)] = *tag;
                            if self.gone(nabor) {
                                deg += self.element_degree(nabor, *tag, None);
                            } else {
                                deg += self.qsize[u(nabor)];
                            }
                        }
                    }
                    // the external degree of enode, back in the degree lists
                    let d = deg - self.qsize[e] + 1;
                    self.push(enode, d);
                    if d < *mdeg {
                        *mdeg = d;
                    }
                    enode = self.llist[e];
                }
            }
            *tag = mtag;
            elmnt = self.llist[u(elmnt)];
        }
    }

    /// `MMDNUM`: the positions of the merged nodes, numbered after their supernode's
    /// representative in increasing order; returns `position[v]`.
    fn number(mut self) -> Vec<Ix> {
        self.count.iter_mut().for_each(|c| *c = 0);
        for v in 0..u(self.n) {
            if self.qsize[v] > 0 {
                continue;
            }
            // the representative (the root of the merged tree) and its running position
            let mut root = self.label[v];
            while self.qsize[u(root)] == 0 {
                root = self.label[u(root)];
            }
            let r = u(root);
            self.count[r] += 1;
            let pos = self.label[r] + self.count[r];
            // shorten the merged tree
            let mut father = v;
            while self.qsize[father] == 0 {
                let up = self.label[father];
                self.label[father] = root;
                father = u(up);
            }
            self.llist[v] = pos;
        }
        (0..u(self.n))
            .map(|v| {
                if self.qsize[v] > 0 {
                    self.label[v]
                } else {
                    self.llist[v]
                }
            })
            .collect()
    }
}

/// SuperLU's `genmmd_` with `delta = 0` on the adjacency structure (`xadj`, `adj`: the
/// neighbours of `v` are `adj[xadj[v]..xadj[v + 1]]`, without `v`, each once, symmetric;
/// `adj` is taken over as the quotient graph's storage): returns `position[v]`, the step
/// at which `v` is eliminated (SuperLU's `perm_c`, the `INVP` of `GENMMD`).
///
/// The structure must be valid, with `n` and `adj.len()` below `2^31 - 1` (the caller,
/// [`super::order`], builds and checks it).
pub(super) fn genmmd(n: Ix, xadj: Vec<Ix>, adj: Vec<Ix>) -> Vec<Ix> {
    if n == 0 {
        return Vec::new();
    }
    // the 0-based node numbers as slots (collected in place)
    let storage: Vec<Slot> = adj.into_iter().map(node_slot).collect();
    let mut m = Mmd::new(n, xadj, storage);
    // the isolated nodes first
    let mut num: Ix = 0;
    let mut nextmd = m.dhead[1];
    while nextmd != NONE {
        let mdnode = u(nextmd);
        nextmd = m.next[mdnode];
        m.marker[mdnode] = MAXINT;
        m.status[mdnode] = Status::Eliminated;
        m.label[mdnode] = num;
        num += 1;
    }
    if num < n {
        m.dhead[1] = NONE;
        let mut tag: Ix = 1;
        let mut mdeg: Ix = 2;
        'order: loop {
            // the minimum degree
            while m.dhead[u(mdeg)] == NONE {
                mdeg += 1;
            }
            // eliminate every node of that degree (delta = 0), then update
            let mdlmt = mdeg;
            let mut ehead = NONE;
            loop {
                let mdnode = m.dhead[u(mdeg)];
                if mdnode == NONE {
                    mdeg += 1;
                    if mdeg > mdlmt {
                        break;
                    }
                    continue;
                }
                let md = u(mdnode);
                let nextmd = m.next[md];
                m.dhead[u(mdeg)] = nextmd;
                if nextmd != NONE {
                    m.prev[u(nextmd)] = NONE;
                }
                m.status[md] = Status::Eliminated;
                m.label[md] = num;
                if num + m.qsize[md] >= n {
                    break 'order;
                }
                tag += 1;
                if tag >= MAXINT {
                    tag = 1;
                    m.reset_markers();
                }
                m.eliminate(mdnode, tag);
                num += m.qsize[md];
                m.llist[md] = ehead;
                ehead = mdnode;
            }
            if num >= n {
                break;
            }
            m.update(ehead, &mut mdeg, &mut tag);
        }
    }
    m.number()
}
