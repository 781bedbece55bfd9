//! The fixed-capacity arena of state nodes.
//!
//! Each node stores its state, the reward of the transition into it, and per action `N(s,a)`,
//! `Q(s,a)`, the masked prior `P(s,a)` and its children `C(s,a)` as a singly linked list through
//! the nodes (`first_child` per action, `next_sibling` per node), so no node needs room for a
//! variable number of children. Indices are `u16`: at most 65 535 nodes, so visit counts fit in
//! `u16` too (a search runs at most [`Budget::MAX_ITERATIONS`](super::Budget::MAX_ITERATIONS)
//! iterations). `|C(s,a)|` is counted along the list when needed rather than stored.
//!
//! What a node keeps of its state is a [`NodeState`]: the state itself (every [`SearchState`] is
//! one), or a compact encoding of it such as [`CompactScene`](super::compact::CompactScene).
//!
//! The storage `S` is anything that derefs to a slice of nodes: a `[Node; N]` array for a
//! `static` or a stack (capacity a const generic, built by a `const fn`), or on the host a boxed
//! slice built element by element, which needs no large stack temporary.

use core::marker::PhantomData;

use crate::action::{Action, ActionMask};

/// A state the search works on: cloneable, with a placeholder for empty slots.
pub trait SearchState: Clone {
    /// The content of a node slot that holds no state yet.
    const EMPTY: Self;
}

/// What a tree node keeps of a [`SearchState`]: the state itself (the blanket impl: exact), or
/// a smaller encoding that [`load`](NodeState::load)s back to a state (e.g.
/// [`CompactScene`](super::compact::CompactScene), lossy). The search steps from the loaded
/// state and stores what it reached.
pub trait NodeState: Clone {
    /// The state this encodes.
    type State: SearchState;
    /// The content of a node slot that holds no state yet.
    const EMPTY: Self;
    /// Encodes `state` into `slot`.
    fn store(state: &Self::State, slot: &mut Self);
    /// The state this slot holds.
    fn load(&self) -> Self::State;
    /// [`Self::load`] into `state`, which it overwrites: for an exact node a copy in place of the
    /// vehicles there are, rather than a new state moved whole into the caller's.
    fn load_into(&self, state: &mut Self::State) {
        *state = self.load();
    }

    /// How the node keeps each prior `P(s, a)`: `f32` for the exact nodes, possibly smaller.
    type Prior: Copy + core::fmt::Debug + PartialEq;
    /// An empty slot's prior.
    const NO_PRIOR: Self::Prior;
    /// Encodes a prior in `[0, 1]`.
    fn store_prior(p: f32) -> Self::Prior;
    /// Decodes a prior.
    fn load_prior(p: Self::Prior) -> f32;
}

impl<T: SearchState> NodeState for T {
    type State = T;
    type Prior = f32;
    const EMPTY: Self = T::EMPTY;
    const NO_PRIOR: f32 = 0.0;
    fn store_prior(p: f32) -> f32 {
        p
    }
    fn load_prior(p: f32) -> f32 {
        p
    }
    fn store(state: &T, slot: &mut T) {
        slot.clone_from(state);
    }
    fn load(&self) -> T {
        self.clone()
    }
    fn load_into(&self, state: &mut T) {
        state.clone_from(self);
    }
}

/// "No node" in a child list. Node 0 is the root, which is never anyone's child, so 0 is free
/// to mean "none" — and an empty node is then all zero bytes (a `static` tree sits in `.bss`).
pub(crate) const NONE: u16 = 0;

/// One state node of the search tree.
///
/// `V(s)`, the node's value when it was created, is not stored: it is `Q(s, ·)`'s initial value,
/// and the nodes the search reads it from (terminal, over-deep, nothing unpruned) are never
/// selected from, so their `Q(s, a)` never move from it.
#[derive(Clone, Debug, PartialEq)]
pub struct Node<St: NodeState> {
    /// The state `s` (as its [`NodeState`] keeps it).
    pub state: St,
    /// Reward of the transition from the parent into this state.
    pub reward: f32,
    /// The state is terminal (its value is 0).
    pub terminal: bool,
    /// Unpruned actions of the state.
    pub legal: ActionMask,
    /// Prior `P(s, a)`, masked and renormalised (with root noise in training), as the
    /// [`NodeState`] keeps it (see [`Node::prior_of`]).
    pub prior: [St::Prior; Action::COUNT],
    /// Visit counts `N(s, a)`.
    pub visits: [u16; Action::COUNT],
    /// Action values `Q(s, a)`, initialised to `V(s)`.
    pub q: [f32; Action::COUNT],
    pub(crate) first_child: [u16; Action::COUNT],
    pub(crate) next_sibling: u16,
}

impl<St: NodeState> Node<St> {
    /// An empty slot.
    pub const EMPTY: Self = Self {
        state: St::EMPTY,
        reward: 0.0,
        terminal: false,
        legal: ActionMask::EMPTY,
        prior: [St::NO_PRIOR; Action::COUNT],
        visits: [0; Action::COUNT],
        q: [0.0; Action::COUNT],
        first_child: [NONE; Action::COUNT],
        next_sibling: NONE,
    };

    /// `P(s, a)`.
    pub fn prior_of(&self, a: Action) -> f32 {
        St::load_prior(self.prior[a.index()])
    }

    /// `V(s)`: the value the node was created with (see the type's docs).
    pub fn value(&self) -> f32 {
        self.q[0]
    }

    /// `Σ_b N(s, b)`.
    pub fn total_visits(&self) -> u32 {
        self.visits.iter().map(|&n| n as u32).sum()
    }
}

/// The arena: nodes `0..len` are in use, node 0 is the root.
#[derive(Clone, Debug)]
pub struct Tree<St, S> {
    nodes: S,
    len: usize,
    _state: PhantomData<St>,
}

impl<St: NodeState, const N: usize> Tree<St, [Node<St>; N]> {
    /// An empty tree with room for `N` nodes, usable in a `static`.
    pub const fn new() -> Self {
        Self {
            nodes: [const { Node::EMPTY }; N],
            len: 0,
            _state: PhantomData,
        }
    }
}

impl<St: NodeState, const N: usize> Default for Tree<St, [Node<St>; N]> {
    fn default() -> Self {
        Self::new()
    }
}

impl<St: NodeState, S: AsRef<[Node<St>]> + AsMut<[Node<St>]>> Tree<St, S> {
    /// A tree over caller-provided storage (its length is the capacity, at most 65 535).
    pub fn with_storage(nodes: S) -> Self {
        Self {
            nodes,
            len: 0,
            _state: PhantomData,
        }
    }

    /// Room for this many nodes (at most 65 535: indices are `u16`).
    pub fn capacity(&self) -> usize {
        self.nodes.as_ref().len().min(u16::MAX as usize)
    }

    /// Nodes in use.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no node is in use.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Whether there is no room for another node.
    pub fn is_full(&self) -> bool {
        self.len >= self.capacity()
    }

    /// Forgets every node (the memory is reused by the next search).
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Node `i`; `None` past the nodes in use.
    pub fn get(&self, i: usize) -> Option<&Node<St>> {
        self.nodes.as_ref()[..self.len].get(i)
    }

    pub(crate) fn get_mut(&mut self, i: usize) -> Option<&mut Node<St>> {
        let len = self.len;
        self.nodes.as_mut()[..len].get_mut(i)
    }

    /// The root, if the tree has one.
    pub fn root(&self) -> Option<&Node<St>> {
        self.get(0)
    }

    /// Takes the next free slot, stores `state` in it and resets its statistics; returns its
    /// index, or `None` when full.
    pub(crate) fn push(&mut self, state: &St::State, reward: f32, terminal: bool) -> Option<u16> {
        if self.is_full() {
            return None;
        }
        let i = self.len;
        let node = self.nodes.as_mut().get_mut(i)?;
        St::store(state, &mut node.state);
        node.reward = reward;
        node.terminal = terminal;
        node.legal = ActionMask::EMPTY;
        node.prior = [St::NO_PRIOR; Action::COUNT];
        node.visits = [0; Action::COUNT];
        node.q = [0.0; Action::COUNT];
        node.first_child = [NONE; Action::COUNT];
        node.next_sibling = NONE;
        self.len += 1;
        Some(i as u16)
    }

    /// Prepends `child` to `C(parent, a)`.
    pub(crate) fn link(&mut self, parent: u16, a: Action, child: u16) {
        let Some(first) = self.get(parent as usize).map(|p| p.first_child[a.index()]) else {
            return;
        };
        if let Some(c) = self.get_mut(child as usize) {
            c.next_sibling = first;
        }
        if let Some(p) = self.get_mut(parent as usize) {
            p.first_child[a.index()] = child;
        }
    }

    /// `|C(parent, a)|`, counted along the list (bounded by the nodes in use).
    pub fn child_count(&self, parent: u16, a: Action) -> usize {
        let Some(p) = self.get(parent as usize) else {
            return 0;
        };
        let mut c = p.first_child[a.index()];
        let mut n = 0;
        while c != NONE && n < self.len {
            n += 1;
            c = self.get(c as usize).map_or(NONE, |c| c.next_sibling);
        }
        n
    }

    /// The `k`-th child of `(parent, a)` (bounded walk of the sibling list).
    pub(crate) fn child(&self, parent: u16, a: Action, k: usize) -> Option<u16> {
        let p = self.get(parent as usize)?;
        let mut c = p.first_child[a.index()];
        for _ in 0..k.min(self.len) {
            c = self.get(c as usize)?.next_sibling;
        }
        (c != NONE).then_some(c)
    }
}
