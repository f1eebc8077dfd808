#pragma once
// Undo and redo for the viewer. The history holds whole states (camera, material and texture tables, media
// densities, render settings: a few kilobytes even for the cover scene's 488 materials), not commands, so an
// undo restores the earlier state exactly, and the render, which depends on nothing else, converges to
// exactly the earlier image. The viewer reports the state every frame; a change becomes one step once no
// edit is under way (no widget held, no camera key or drag), so one slider drag or one flight is one step.

#include <cstddef>
#include <deque>
#include <optional>
#include <utility>

namespace glint::viewer {

template <class State>
class EditHistory {
public:
    explicit EditHistory(size_t max_steps = 256) : m_max_steps(max_steps) {}

    /// Forgets every step and starts from `state` (a scene opened).
    void reset(State state) {
        m_committed = std::move(state);
        m_undo.clear();
        m_redo.clear();
    }

    /// The state now, and whether an edit is under way. A finished change becomes an undo step and clears
    /// the redo steps. Returns whether it did.
    bool observe(const State& now, bool editing) {
        if (editing || now == m_committed) return false;
        m_undo.push_back(std::move(m_committed));
        if (m_undo.size() > m_max_steps) m_undo.pop_front();
        m_redo.clear();
        m_committed = now;
        return true;
    }

    /// The state before the last step, or nothing when there is none. A change not yet observed counts as
    /// the last step.
    std::optional<State> undo(const State& now) { return step(now, m_undo, m_redo); }

    /// The state the last undo left, or nothing (none, or an edit since).
    std::optional<State> redo(const State& now) { return step(now, m_redo, m_undo); }

    /// The state of the last step (what undo returns to after a change).
    const State& committed() const { return m_committed; }
    size_t undo_steps() const { return m_undo.size(); }
    size_t redo_steps() const { return m_redo.size(); }
    size_t max_steps() const { return m_max_steps; }

private:
    /// Moves the committed state onto `to` and makes the newest of `from` the committed one.
    std::optional<State> step(const State& now, std::deque<State>& from, std::deque<State>& to) {
        observe(now, false);
        if (from.empty()) return std::nullopt;
        to.push_back(std::move(m_committed));
        m_committed = std::move(from.back());
        from.pop_back();
        return m_committed;
    }

    size_t m_max_steps;
    State m_committed{};
    std::deque<State> m_undo, m_redo;
};

}  // namespace glint::viewer
