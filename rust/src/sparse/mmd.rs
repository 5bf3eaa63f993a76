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

/// No node.
const NONE: usize = usize::MAX;

/// SuperLU's `maxint` (`2^31 - 1`): the marker of nodes never to be marked again, and the
/// bound at which the tags are reset (as in the C code, so that the markers agree).
const MAXINT: usize = 2_147_483_647;

/// A slot of the quotient graph's storage: a node `v` is stored as `v + 1`, the end of a
/// list as `0` ([`END`]), a link to node `v`'s storage as `-(v + 1)` (the C code's 1-based
/// values, read through [`slot`]).
type Slot = i64;

/// The end of a list in its storage.
const END: Slot = 0;

/// What a slot holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Entry {
    /// A neighbour.
    Node(usize),
    /// The list continues in this node's storage.
    Link(usize),
    /// The list ends here.
    End,
}

/// Reads a slot.
#[inline]
fn slot(s: Slot) -> Entry {
    match s {
        0 => Entry::End,
        s if s > 0 => Entry::Node((s - 1) as usize),
        s => Entry::Link((-s - 1) as usize),
    }
}

/// A slot holding node `v`.
#[inline]
fn node_slot(v: usize) -> Slot {
    v as Slot + 1
}

/// A slot linking to node `v`'s storage.
#[inline]
fn link_slot(v: usize) -> Slot {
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

/// The working state of the ordering.
struct Mmd {
    n: usize,
    /// Start of each node's storage in `adj` (`n + 1` entries).
    xadj: Vec<usize>,
    /// The quotient graph's storage.
    adj: Vec<Slot>,
    /// First node of the degree list of each degree (the C code's external degree + 1,
    /// from 1 to `n`), [`NONE`] for an empty list.
    dhead: Vec<usize>,
    /// Next and previous node in a degree list ([`NONE`]: none; a node without a previous
    /// one is the head of the list `deg`).
    next: Vec<usize>,
    prev: Vec<usize>,
    deg: Vec<usize>,
    status: Vec<Status>,
    /// Neighbours after the purge, plus 1 (`Update` and `Outmatched` nodes).
    count: Vec<usize>,
    /// Representative of a `Merged` node; position (elimination number) of an
    /// `Eliminated` one.
    label: Vec<usize>,
    /// Size of each supernode (0 once merged).
    qsize: Vec<usize>,
    /// Temporary linked lists (new elements; eliminated neighbours; nodes to update).
    llist: Vec<usize>,
    marker: Vec<usize>,
}

impl Mmd {
    /// `MMDINT`: supernodes of size 1, the degree lists by initial degree (each node put
    /// at the head of its list, in increasing order).
    fn new(n: usize, xadj: Vec<usize>, adj: Vec<Slot>) -> Self {
        let mut m = Mmd {
            n,
            xadj,
            adj,
            dhead: vec![NONE; n + 2],
            next: vec![NONE; n],
            prev: vec![NONE; n],
            deg: vec![0; n],
            status: vec![Status::Listed; n],
            count: vec![0; n],
            label: vec![0; n],
            qsize: vec![1; n],
            llist: vec![NONE; n],
            marker: vec![0; n],
        };
        for v in 0..n {
            let d = m.xadj[v + 1] - m.xadj[v] + 1;
            m.push(v, d);
        }
        m
    }

    /// Puts `v` at the head of the degree list `d`.
    #[inline]
    fn push(&mut self, v: usize, d: usize) {
        let first = self.dhead[d];
        self.next[v] = first;
        self.prev[v] = NONE;
        self.deg[v] = d;
        self.status[v] = Status::Listed;
        if first != NONE {
            self.prev[first] = v;
        }
        self.dhead[d] = v;
    }

    /// Takes `v` out of its degree list.
    #[inline]
    fn unlink(&mut self, v: usize) {
        let (nx, pv) = (self.next[v], self.prev[v]);
        if nx != NONE {
            self.prev[nx] = pv;
        }
        if pv != NONE {
            self.next[pv] = nx;
        } else {
            self.dhead[self.deg[v]] = nx;
        }
    }

    /// An eliminated or merged node (`DFORW < 0`).
    #[inline]
    fn gone(&self, v: usize) -> bool {
        matches!(self.status[v], Status::Eliminated | Status::Merged)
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
    fn storage(&self, v: usize) -> (usize, usize) {
        (self.xadj[v], self.xadj[v + 1])
    }

    /// `MMDELM`: eliminates `mdnode`, forms its element (the reachable set, written over
    /// its own storage and, when that is full, over the storage of the elements it
    /// absorbs), takes the reachable nodes out of the degree lists, purges their lists and
    /// merges those left without other neighbours into `mdnode`.
    fn eliminate(&mut self, mdnode: usize, tag: usize) {
        self.marker[mdnode] = tag;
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
            if self.marker[nabor] >= tag {
                continue;
            }
            self.marker[nabor] = tag;
            if self.gone(nabor) {
                self.llist[nabor] = elmnt;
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
                    if self.marker[node] >= tag || self.gone(node) {
                        continue;
                    }
                    self.marker[node] = tag;
                    // use the storage of the eliminated nodes when mdnode's is full
                    while rloc >= rlmt {
                        let Entry::Link(l) = slot(self.adj[rlmt]) else {
                            unreachable!("minimum degree: element storage without a link");
                        };
                        rloc = self.xadj[l];
                        rlmt = self.xadj[l + 1] - 1;
                    }
                    self.adj[rloc] = node_slot(node);
                    rloc += 1;
                }
                break;
            }
            elmnt = self.llist[elmnt];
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
                if self.status[rnode] == Status::Listed {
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
                    if self.marker[nabor] >= tag {
                        continue;
                    }
                    self.adj[xqnbr] = node_slot(nabor);
                    xqnbr += 1;
                }
                let nqnbrs = xqnbr - jstrt;
                if nqnbrs == 0 {
                    // no active neighbour left: merge rnode with mdnode
                    self.qsize[mdnode] += self.qsize[rnode];
                    self.qsize[rnode] = 0;
                    self.marker[rnode] = MAXINT;
                    self.status[rnode] = Status::Merged;
                    self.label[rnode] = mdnode;
                } else {
                    // flag rnode for a degree update, mdnode becomes its neighbour
                    self.status[rnode] = Status::Update;
                    self.count[rnode] = nqnbrs + 1;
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

    /// Adds to `deg` the unmarked nodes of element `e`'s list (marking them), skipping
    /// `skip` and, when `skip_merged`, the merged nodes; with `absorb`, the flagged nodes
    /// met again are merged into `enode` (two neighbours: indistinguishable) or
    /// outmatched (`MMDUPD`'s walk of the second element of a node with two neighbours).
    fn element_degree(&mut self, e: usize, tag: usize, enode: Option<usize>) -> usize {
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
                let Some(enode) = enode else {
                    // the walk of an element neighbour of a node with more neighbours
                    if self.marker[node] < tag {
                        self.marker[node] = tag;
                        deg += self.qsize[node];
                    }
                    continue;
                };
                if node == enode || self.qsize[node] == 0 {
                    continue;
                }
                if self.marker[node] < tag {
                    self.marker[node] = tag;
                    deg += self.qsize[node];
                } else if self.status[node] == Status::Update {
                    if self.count[node] == 2 {
                        // indistinguishable from enode: a new supernode
                        self.qsize[enode] += self.qsize[node];
                        self.qsize[node] = 0;
                        self.marker[node] = MAXINT;
                        self.status[node] = Status::Merged;
                        self.label[node] = enode;
                    } else {
                        self.status[node] = Status::Outmatched;
                    }
                }
            }
            break;
        }
        deg
    }

    /// `MMDUPD`: the external degrees of the nodes of the new elements `ehead` (chained
    /// through `llist`), put back in the degree lists; `mdeg` is lowered to the smallest.
    fn update(&mut self, ehead: usize, mdeg: &mut usize, tag: &mut usize) {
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
                    if self.qsize[enode] == 0 {
                        continue;
                    }
                    deg0 += self.qsize[enode];
                    self.marker[enode] = mtag;
                    if self.status[enode] != Status::Update {
                        continue;
                    }
                    if self.count[enode] == 2 {
                        self.llist[enode] = q2head;
                        q2head = enode;
                    } else {
                        self.llist[enode] = qxhead;
                        qxhead = enode;
                    }
                }
                break;
            }
            for (head, two) in [(q2head, true), (qxhead, false)] {
                let mut enode = head;
                while enode != NONE {
                    if self.status[enode] != Status::Update {
                        enode = self.llist[enode];
                        continue;
                    }
                    *tag += 1;
                    let mut deg = deg0;
                    if two {
                        // the other neighbour of enode
                        let istrt = self.xadj[enode];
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
                            deg += self.qsize[nabor];
                        }
                    } else {
                        // every unmarked neighbour, and the nodes of element neighbours
                        let (istrt, istop) = self.storage(enode);
                        for i in istrt..istop {
                            let nabor = match slot(self.adj[i]) {
                                Entry::Node(v) => v,
                                Entry::End | Entry::Link(_) => break,
                            };
                            if self.marker[nabor] >= *tag {
                                continue;
                            }
                            self.marker[nabor] = *tag;
                            if self.gone(nabor) {
                                deg += self.element_degree(nabor, *tag, None);
                            } else {
                                deg += self.qsize[nabor];
                            }
                        }
                    }
                    // the external degree of enode, back in the degree lists
                    let d = deg - self.qsize[enode] + 1;
                    self.push(enode, d);
                    if d < *mdeg {
                        *mdeg = d;
                    }
                    enode = self.llist[enode];
                }
            }
            *tag = mtag;
            elmnt = self.llist[elmnt];
        }
    }

    /// `MMDNUM`: the positions of the merged nodes, numbered after their supernode's
    /// representative in increasing order; returns `position[v]`.
    fn number(mut self) -> Vec<usize> {
        let n = self.n;
        // the representative's running position, or the merged node's parent
        for v in 0..n {
            if self.qsize[v] > 0 {
                continue;
            }
            let mut root = self.label[v];
            while self.qsize[root] == 0 {
                root = self.label[root];
            }
            self.count[root] += 1;
            let pos = self.label[root] + self.count[root];
            // shorten the merged tree
            let mut father = v;
            while self.qsize[father] == 0 {
                let up = self.label[father];
                self.label[father] = root;
                father = up;
            }
            self.llist[v] = pos;
        }
        (0..n)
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
/// neighbours of `v` are `adj[xadj[v]..xadj[v + 1]]`, without `v`, each once, symmetric):
/// returns `position[v]`, the step at which `v` is eliminated (SuperLU's `perm_c`, the
/// `INVP` of `GENMMD`).
///
/// The structure must be valid (the caller, [`super::order`], builds it); an empty one
/// gives the identity.
pub(super) fn genmmd(n: usize, xadj: Vec<usize>, adj: &[usize]) -> Vec<usize> {
    if n == 0 {
        return Vec::new();
    }
    let storage: Vec<Slot> = adj.iter().map(|&v| node_slot(v)).collect();
    let mut m = Mmd::new(n, xadj, storage);
    // the isolated nodes first
    let mut num = 0;
    let mut nextmd = m.dhead[1];
    while nextmd != NONE {
        let mdnode = nextmd;
        nextmd = m.next[mdnode];
        m.marker[mdnode] = MAXINT;
        m.status[mdnode] = Status::Eliminated;
        m.label[mdnode] = num;
        num += 1;
    }
    if num < n {
        m.dhead[1] = NONE;
        let mut tag = 1;
        let mut mdeg = 2;
        'order: loop {
            // the minimum degree
            while m.dhead[mdeg] == NONE {
                mdeg += 1;
            }
            // eliminate every node of that degree (delta = 0), then update
            let mdlmt = mdeg;
            let mut ehead = NONE;
            loop {
                let mdnode = m.dhead[mdeg];
                if mdnode == NONE {
                    mdeg += 1;
                    if mdeg > mdlmt {
                        break;
                    }
                    continue;
                }
                let nextmd = m.next[mdnode];
                m.dhead[mdeg] = nextmd;
                if nextmd != NONE {
                    m.prev[nextmd] = NONE;
                }
                m.status[mdnode] = Status::Eliminated;
                m.label[mdnode] = num;
                if num + m.qsize[mdnode] >= n {
                    break 'order;
                }
                tag += 1;
                if tag >= MAXINT {
                    tag = 1;
                    m.reset_markers();
                }
                m.eliminate(mdnode, tag);
                num += m.qsize[mdnode];
                m.llist[mdnode] = ehead;
                ehead = mdnode;
            }
            if num >= n {
                break;
            }
            m.update(ehead, &mut mdeg, &mut tag);
        }
    }
    m.count.iter_mut().for_each(|c| *c = 0);
    m.number()
}
