//! Which contacts share a block of the general path's programs: an agent
//! with limits couples its contacts (its rows sum over them), so its
//! contacts and rows form one block; every other contact is a block of its
//! own.

use crate::allocate::conclude::Context;

/// One block's contacts (grasp indices, in the agent's order) and agent
/// rows (indices into [`Context::rows`]).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Group {
    pub contacts: Vec<usize>,
    pub rows: Vec<usize>,
}

/// The blocks of a problem, in program order, and where each contact is.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Groups {
    pub groups: Vec<Group>,
    /// Per contact: its block, and its position among the block's contacts.
    pub place: Vec<(usize, usize)>,
}

impl Groups {
    /// Contacts without agent rows first, each alone, in grasp order; then
    /// each agent that has rows, with its contacts and rows.
    pub(crate) fn of(ctx: &Context<'_>) -> Groups {
        let n = ctx.contacts.len();
        let mut owner: Vec<Option<usize>> = vec![None; n];
        let mut groups: Vec<Group> = Vec::new();
        let mut agent_group: Vec<Option<usize>> = vec![None; ctx.grasp.agents().len()];
        for (r, row) in ctx.rows.iter().enumerate() {
            let g = *agent_group[row.agent].get_or_insert_with(|| {
                groups.push(Group {
                    contacts: ctx.grasp.agents()[row.agent].contacts.clone(),
                    rows: Vec::new(),
                });
                groups.len() - 1
            });
            groups[g].rows.push(r);
        }
        for (g, group) in groups.iter().enumerate() {
            for &i in &group.contacts {
                owner[i] = Some(g);
            }
        }
        let mut singles: Vec<Group> = (0..n)
            .filter(|&i| owner[i].is_none())
            .map(|i| Group {
                contacts: vec![i],
                rows: Vec::new(),
            })
            .collect();
        // Singles first (the common case without agents keeps block i =
        // contact i), then the coupled blocks.
        singles.extend(groups);
        let groups = singles;
        let mut place = vec![(0, 0); n];
        for (g, group) in groups.iter().enumerate() {
            for (j, &i) in group.contacts.iter().enumerate() {
                place[i] = (g, j);
            }
        }
        Groups { groups, place }
    }
}
