#include "viewer/viewer.h"

#include "film/image_io.h"
#include "provenance.h"
#include "render/error_bench.h"
#include "sceneio/scene_json.h"
#include "scene/builtin_scenes.h"
#include "sceneio/scene_source.h"
#include "viewer/camera_controller.h"
#include "viewer/config_dir.h"
#include "viewer/edit_history.h"
#include "viewer/file_writer.h"
#include "viewer/render_worker.h"
#include "viewer/screenshot_name.h"

// glad before GLFW, so that GLFW does not pull in the system GL header.
#include <glad/gl.h>
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_stdlib.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <malloc.h>
#include <algorithm>
#include <array>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <thread>

namespace glint::viewer {

namespace {

using Clock = std::chrono::steady_clock;


std::string local_timestamp() {
    std::time_t now = std::time(nullptr);
    std::tm tm{};
    localtime_r(&now, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", &tm);
    return buf;
}

/// Whether two shared tables hold the same values: the same table, or equal contents.
template <class T>
bool same_table(const std::shared_ptr<const T>& a, const std::shared_ptr<const T>& b) {
    return a == b || (a && b && *a == *b);
}

/// Everything an edit in the viewer can change, as undo and redo keep it. The tables are shared between
/// states while unchanged, so a camera step costs a few hundred bytes even for the cover scene's 488
/// materials (its full tables are about 50 KB).
struct EditState {
    CameraDesc camera;
    std::shared_ptr<const std::vector<Material>> materials;
    std::shared_ptr<const std::vector<Texture>> textures;  ///< the editable values of the scene's textures
    std::shared_ptr<const std::vector<float>> densities;  ///< of every object, group by group
    RenderSettings settings;
    int spp_target = 0;
    bool adaptive = false;
    float noise_target = 0.02f;
    bool operator==(const EditState& o) const {
        return camera == o.camera && same_table(materials, o.materials) && same_table(textures, o.textures) &&
               same_table(densities, o.densities) && settings == o.settings && spp_target == o.spp_target &&
               adaptive == o.adaptive && noise_target == o.noise_target;
    }
};

class Viewer {
public:
    Viewer(const ViewerOptions& options, GLFWwindow* window) : m_options(options), m_window(window) {
        m_settings.width = options.width;
        m_settings.height = options.height;
        m_settings.seed = options.seed;
        m_settings.integrator = options.integrator;
        m_settings.sampler = options.sampler;
        m_threads = options.threads > 0 ? options.threads : ThreadPool::hardware_threads();
        m_spp_target = options.exit_after_spp;
        // Scripted runs and narrow windows start with the panel hidden (F2 shows it), so the picture has the room.
        m_show_panel = options.exit_after_spp == 0 && options.width >= 640;
        m_panel_width = std::clamp(options.width * 0.4f, 280.0f, 420.0f);
        glfwSetWindowUserPointer(window, this);  // for on_key
        glfwSetWindowCloseCallback(window, [](GLFWwindow* w) {
            // The window manager's close button: with unsaved edits, ask first.
            auto* self = static_cast<Viewer*>(glfwGetWindowUserPointer(w));
            if (self && self->m_dirty && !self->m_quit_confirmed) {
                glfwSetWindowShouldClose(w, GLFW_FALSE);
                self->m_confirm_quit = true;
            }
        });
        glGenTextures(1, &m_image_texture);
        glGenTextures(1, &m_overlay_texture);
        glGenTextures(1, &m_ref_texture);
        for (GLuint t : {m_image_texture, m_overlay_texture, m_ref_texture}) {
            glBindTexture(GL_TEXTURE_2D, t);
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);  // preview blocks stay crisp
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        }
    }

    ~Viewer() {
        glfwSetWindowUserPointer(m_window, nullptr);
        glDeleteTextures(1, &m_image_texture);
        glDeleteTextures(1, &m_overlay_texture);
        glDeleteTextures(1, &m_ref_texture);
    }

    /// Loads a scene and starts rendering it; on failure keeps the current one and says why.
    bool open_scene(const std::string& arg) {
        // Whatever goes wrong (a broken file, a scene too big for memory), the scene on screen stays.
        try {
            return open_scene_or_throw(arg);
        } catch (const std::bad_alloc&) {
            return fail(arg + ": out of memory while loading the scene");
        } catch (const std::exception& e) {
            return fail(arg + ": " + e.what());
        }
    }

    bool open_scene_or_throw(const std::string& arg) {
        Result<Scene> scene = load_scene_source(arg);
        if (!scene) return fail(scene.error());
        Result<CompiledScene> compiled = compile_scene(*scene);
        if (!compiled) return fail(arg + ": " + compiled.error());
        m_scene = std::move(scene).value();
        m_pick = std::move(compiled).value();
        m_render_scene = std::make_shared<CompiledScene>(m_pick);
        m_scene_arg = arg;
        m_settings.max_depth = m_scene.defaults.max_depth;
        m_camera = m_scene.camera;
        m_controller.reset(m_camera);
        m_selected.reset();
        m_status = "opened " + (m_scene.name.empty() ? arg : m_scene.name);
        for (const std::string& w : m_pick.warnings) m_status += "; warning: " + w;
        m_error_history.clear();
        m_scene_shown = false;
        submit(true);
        m_dirty = false;  // nothing edited yet
        m_history.reset(capture());
        std::string dir = m_options.screenshot_dir.empty() ? "." : m_options.screenshot_dir;
        m_save_path = dir + "/" + (m_scene.name.empty() ? std::string("scene") : m_scene.name) + "-edited.json";
        return true;
    }

    /// GLFW key callback (chained by ImGui's backend): presses are queued so that a tap shorter than a frame
    /// still counts.
    static void on_key(GLFWwindow* window, int key, int, int action, int mods) {
        auto* viewer = static_cast<Viewer*>(glfwGetWindowUserPointer(window));
        // A key pressed with Ctrl belongs to a shortcut until it is released, even after Ctrl is let go
        // first (as xdotool does): Ctrl+S never turns into a step back.
        if (viewer && action == GLFW_PRESS && (mods & GLFW_MOD_CONTROL)) viewer->m_chord_keys.push_back(key);
        if (viewer && action == GLFW_RELEASE) std::erase(viewer->m_chord_keys, key);
        if (action != GLFW_PRESS) return;
        if (auto* self = viewer) {
            if (key == GLFW_KEY_Q && (mods & GLFW_MOD_CONTROL)) self->m_quit_requested = true;
            if (key == GLFW_KEY_S && (mods & GLFW_MOD_CONTROL)) self->m_save_requested = true;
            if (key == GLFW_KEY_Z && (mods & GLFW_MOD_CONTROL)) (mods & GLFW_MOD_SHIFT ? self->m_redo_requested : self->m_undo_requested) = true;
            if (key == GLFW_KEY_Y && (mods & GLFW_MOD_CONTROL)) self->m_redo_requested = true;
            // A key pressed with Ctrl is a shortcut, never a step of the camera (Ctrl+S is not "back").
            if (!(mods & GLFW_MOD_CONTROL)) self->m_pressed_keys.push_back(key);
        }
    }

    /// Runs until the window closes (or the --exit-after-spp target is reached); returns the exit status.
    int run() {
        auto last = Clock::now();
        m_rate_window_start = last;
        while (!glfwWindowShouldClose(m_window)) {
            auto frame_start = Clock::now();
            float dt = std::chrono::duration<float>(frame_start - last).count();
            last = frame_start;
            glfwPollEvents();
            ImGui_ImplOpenGL3_NewFrame();
            ImGui_ImplGlfw_NewFrame();
            ImGui::NewFrame();

            bool new_image = update_frame();
            collect_writes();
            handle_input(dt);
            draw_image();
            draw_panels();
            follow_window();
            update_history();
            if (m_show_help) draw_help();
            draw_quit_dialog();
            draw_status();
            ImGui::Render();

            // Redraw only when something on screen can have changed: a new image, input, or the 150 ms after
            // input (ImGui's own hover and fade effects). Presenting an unchanged picture again costs a
            // software GL (Mesa under Xvfb) about a core's worth of time that the render threads want.
            const ImGuiIO& io = ImGui::GetIO();
            bool input = io.MouseDelta.x != 0.0f || io.MouseDelta.y != 0.0f || io.MouseWheel != 0.0f ||
                         !io.InputQueueCharacters.empty() || ImGui::IsAnyMouseDown() || any_key_down() || m_key_event;
            if (input) m_last_input = frame_start;
            int fb_w, fb_h;
            glfwGetFramebufferSize(m_window, &fb_w, &fb_h);
            bool resized = fb_w != m_last_fb_w || fb_h != m_last_fb_h;
            m_last_fb_w = fb_w;
            m_last_fb_h = fb_h;
            if (new_image || resized || frame_start - m_last_input < std::chrono::milliseconds(150) || m_status != m_drawn_status) {
                m_drawn_status = m_status;
                glViewport(0, 0, fb_w, fb_h);
                glClearColor(0.08f, 0.08f, 0.08f, 1.0f);
                glClear(GL_COLOR_BUFFER_BIT);
                ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
                glfwSwapBuffers(m_window);
                ++m_redraws;
            }
            ++m_frames;
            if (frame_start - m_rate_window_start >= std::chrono::seconds(1)) {
                double s = std::chrono::duration<double>(frame_start - m_rate_window_start).count();
                m_loop_fps = m_frames / s;
                m_redraw_fps = m_redraws / s;
                m_loop_fps_min = std::min(m_loop_fps_min, m_loop_fps);
                m_frames = m_redraws = 0;
                m_rate_window_start = frame_start;
            }

            if (m_options.exit_after_spp > 0) trace_frame();
            if (m_options.exit_after_spp > 0 && m_frame.job == m_job && m_frame.spp >= m_options.exit_after_spp)
                return finish_exit_after_spp();
            // A frame limiter: under Xvfb swaps do not wait for a display, and the render threads want the CPU.
            auto elapsed = Clock::now() - frame_start;
            auto budget = std::chrono::microseconds(1000000 / 120);
            if (elapsed < budget) std::this_thread::sleep_for(budget - elapsed);
        }
        print_session_summary();
        return 0;
    }

    /// One line on stderr about responsiveness: how fast changes showed, and the slowest UI second.
    void print_session_summary() {
        if (m_response_ms.empty()) {
            std::fprintf(stderr, "glint: viewer: no changes; slowest UI second %.0f fps\n", m_loop_fps_min);
            return;
        }
        std::vector<double> r = m_response_ms;
        std::sort(r.begin(), r.end());
        std::fprintf(stderr, "glint: viewer: %zu changes, response median %.1f ms, 90th %.1f ms, max %.1f ms; slowest UI second %.0f fps\n",
                     r.size(), r[r.size() / 2], r[r.size() * 9 / 10], r.back(), m_loop_fps_min);
    }

private:
    bool fail(const std::string& message) {
        m_status = "error: " + message;
        std::fprintf(stderr, "glint: %s\n", message.c_str());
        return false;
    }

    /// Sends the current description, camera and settings to the worker, restarting the accumulation.
    void submit(bool geometry_or_camera_changed) {
        RenderJob job;
        job.scene = m_render_scene;
        for (const MaterialDesc& m : m_scene.materials) job.materials.push_back(m.params);
        job.textures = m_pick.textures;  // resolved image and Perlin indices, with the editable values below
        for (size_t i = 0; i < job.textures.size() && i < m_scene.textures.size(); ++i) {
            const Texture& d = m_scene.textures[i].params;
            job.textures[i].color = d.color;
            job.textures[i].scale = d.scale;
            job.textures[i].even = d.even;
            job.textures[i].odd = d.odd;
        }
        for (uint32_t g = 0; g < m_scene.groups.size(); ++g)
            for (uint32_t o = 0; o < m_scene.groups[g].objects.size(); ++o)
                if (m_scene.groups[g].objects[o].density > 0.0f)
                    job.densities.push_back({g, o, m_scene.groups[g].objects[o].density});
        job.camera = m_camera;
        job.settings = m_settings;
        job.spp_target = m_spp_target;
        job.threads = m_threads;
        job.paused = m_paused;
        job.geometry_or_camera_changed = geometry_or_camera_changed;
        m_job = m_worker.submit(std::move(job));
        m_dirty = true;
        ++m_edits;
        m_change_time = Clock::now();
        m_first_change_frame_pending = true;
    }

    /// Shift+R: the render settings as the viewer started (size, threads, estimator, sampler, seed, targets,
    /// exposure, panel shown) and the scene's depth; an edit like any other, so Ctrl+Z brings them back.
    void reset_render_settings() {
        m_settings.width = m_options.width;
        m_settings.height = m_options.height;
        m_settings.seed = m_options.seed;
        m_settings.integrator = m_options.integrator;
        m_settings.sampler = m_options.sampler;
        m_settings.max_depth = m_scene.defaults.max_depth;
        m_settings.noise_threshold = 0.0f;
        m_adaptive = false;
        m_noise_target = 0.02f;
        m_follow_window = false;
        m_threads = m_options.threads > 0 ? m_options.threads : ThreadPool::hardware_threads();
        m_spp_target = m_options.exit_after_spp;
        m_paused = false;
        m_exposure = 1.0f;
        m_status = "render settings reset to the start-up ones";
        submit(true);
    }

    /// Page Down / Page Up: the next or previous built-in scene (from a file: the first or last).
    void step_builtin_scene(int step) {
        const auto& all = builtin_scenes();
        int n = static_cast<int>(all.size()), at = -1;
        for (int i = 0; i < n; ++i)
            if (all[i].name == m_scene.name && m_scene_arg == m_scene.name) at = i;
        int next = at < 0 ? (step > 0 ? 0 : n - 1) : ((at + step) % n + n) % n;
        open_scene(std::string(all[next].name));
    }

    /// The state now; tables equal to the last step's share its copies.
    EditState capture() const {
        const EditState& last = m_history.committed();
        EditState e;
        e.camera = m_camera;
        auto table = [](const auto& previous, auto&& current) {
            using V = std::decay_t<decltype(current)>;
            if (previous && *previous == current) return previous;
            return std::shared_ptr<const V>(std::make_shared<V>(std::move(current)));
        };
        std::vector<Material> materials;
        materials.reserve(m_scene.materials.size());
        for (const MaterialDesc& m : m_scene.materials) materials.push_back(m.params);
        e.materials = table(last.materials, std::move(materials));
        std::vector<Texture> textures;
        textures.reserve(m_scene.textures.size());
        for (const TextureDesc& t : m_scene.textures) textures.push_back(t.params);
        e.textures = table(last.textures, std::move(textures));
        std::vector<float> densities;
        for (const Group& g : m_scene.groups)
            for (const Object& o : g.objects) densities.push_back(o.density);
        e.densities = table(last.densities, std::move(densities));
        e.settings = m_settings;
        e.spp_target = m_spp_target;
        e.adaptive = m_adaptive;
        e.noise_target = m_noise_target;
        return e;
    }

    void apply(const EditState& e) {
        bool camera_changed = !(e.camera == m_camera);
        bool size_changed = e.settings.width != m_settings.width || e.settings.height != m_settings.height;
        m_camera = e.camera;
        for (size_t i = 0; i < e.materials->size() && i < m_scene.materials.size(); ++i) m_scene.materials[i].params = (*e.materials)[i];
        for (size_t i = 0; i < e.textures->size() && i < m_scene.textures.size(); ++i) m_scene.textures[i].params = (*e.textures)[i];
        size_t k = 0;
        for (Group& g : m_scene.groups)
            for (Object& o : g.objects)
                if (k < e.densities->size()) o.density = (*e.densities)[k++];
        m_settings = e.settings;
        m_spp_target = e.spp_target;
        m_adaptive = e.adaptive;
        m_noise_target = e.noise_target;
        submit(camera_changed || size_changed);
    }

    /// Ctrl+Z and Ctrl+Shift+Z (or Ctrl+Y), and the history's view of what changed this frame.
    void update_history() {
        const ImGuiIO& io = ImGui::GetIO();
        if ((m_undo_requested || m_redo_requested) && !io.WantTextInput) {
            bool undo = m_undo_requested;
            std::optional<EditState> state = undo ? m_history.undo(capture()) : m_history.redo(capture());
            if (state) {
                apply(*state);
                m_status = std::string(undo ? "undone" : "redone") + " (" + std::to_string(m_history.undo_steps()) + " to undo, " +
                           std::to_string(m_history.redo_steps()) + " to redo)";
            } else {
                m_status = undo ? "nothing to undo" : "nothing to redo";
            }
        }
        m_undo_requested = m_redo_requested = false;
        // An edit is under way while a widget is held, a camera key is down or the mouse drags the view.
        bool editing = ImGui::IsAnyItemActive() || any_key_down() || (m_left_pressed_on_image && m_left_dragging) ||
                       (ImGui::IsMouseDown(ImGuiMouseButton_Right) && !io.WantCaptureMouse);
        // Only a scripted run describes its steps, so only it keeps a copy of the state before.
        std::optional<EditState> before;
        if (m_options.exit_after_spp > 0) before = m_history.committed();
        if (m_history.observe(capture(), editing) && before)
            std::fprintf(stderr, "glint: viewer: edit step: %s\n", describe_step(*before, m_history.committed()).c_str());
    }

    /// What one undo step changed, for the scripted run's trace: "material 3 metal", "camera", ...
    static std::string describe_step(const EditState& a, const EditState& b) {
        std::string out;
        auto add = [&out](const std::string& part) { out += (out.empty() ? "" : ", ") + part; };
        if (!(a.camera == b.camera)) add("camera");
        if (a.materials && b.materials && a.materials->size() == b.materials->size()) {
            for (size_t i = 0; i < a.materials->size(); ++i)
                if (!((*a.materials)[i] == (*b.materials)[i]))
                    add("material " + std::to_string(i) + " " + material_type_names[static_cast<int>((*b.materials)[i].type)]);
        } else if (a.materials != b.materials) {
            add("materials");
        }
        if (!same_table(a.textures, b.textures)) add("textures");
        if (!same_table(a.densities, b.densities)) add("media");
        if (!(a.settings == b.settings) || a.spp_target != b.spp_target || a.adaptive != b.adaptive ||
            a.noise_target != b.noise_target)
            add("render settings");
        return out;
    }

    /// A scripted run (--exit-after-spp) reports on stderr, after each frame, what a script driving the
    /// window with synthetic input would otherwise have to guess with sleeps: the window ready for input,
    /// each change of the status line, the panel and any popup list shown or gone, and (update_history)
    /// each edit step. A script waits for the effect of one action before it sends the next: input events
    /// that arrive within one frame reach ImGui 1.86 as one (the last position with the click), so on a
    /// slow machine (a sanitizer build) a click sent too soon lands where the next one was aimed. Shown
    /// means drawn in two frames: ImGui lays out a window or popup unseen in its first.
    void trace_frame() {
        auto say = [](const std::string& what) { std::fprintf(stderr, "glint: viewer: %s\n", what.c_str()); };
        if (++m_trace.frames == 3) say("ready");
        // The input this frame saw, whenever it differs from the last frame's: "input: pointer 357,378
        // buttons [0] keys [341 83]" (ImGui's mouse buttons, GLFW's key codes). A script that sends one
        // press, one release or one move at a time and waits for the state it expects gets each into a
        // frame of its own, as a person's hand would: ImGui 1.86 misses a key pressed and released within
        // one frame, and takes two clicks in one frame for one, at the second's place.
        const ImGuiIO& io = ImGui::GetIO();
        TraceInput now;
        now.pos = {io.MousePos.x, io.MousePos.y};
        std::copy(std::begin(io.MouseDown), std::end(io.MouseDown), now.mouse.begin());
        std::copy(std::begin(io.KeysDown), std::end(io.KeysDown), now.keys.begin());
        if (!(now == m_trace.input)) {
            std::string line = "input: pointer " + std::to_string(static_cast<long>(std::lround(now.pos[0]))) + "," +
                               std::to_string(static_cast<long>(std::lround(now.pos[1]))) + " buttons [";
            auto list = [&line](const auto& down) {
                bool first = true;
                for (size_t i = 0; i < down.size(); ++i) {
                    if (!down[i]) continue;
                    if (!first) line += ' ';
                    line += std::to_string(i);
                    first = false;
                }
                line += "]";
            };
            list(now.mouse);
            line += " keys [";
            list(now.keys);
            if (io.MousePos.x > -1e30f) say(line);  // not before the pointer is in the window
        }
        m_trace.input = now;
        if (m_trace.frames >= 3 && m_status != m_trace.status) {
            m_trace.status = m_status;
            if (!m_status.empty()) say("status: " + m_status);
        }
        auto edge = [&](bool open, int& frames, bool& shown, const char* on, const char* off) {
            frames = open ? frames + 1 : 0;
            if (frames == 2 && !shown) say(on);
            if (frames >= 2) shown = true;
            if (!open && shown) say(off), shown = false;
        };
        edge(m_show_panel, m_trace.panel_frames, m_trace.panel_shown, "panel shown", "panel hidden");
        edge(ImGui::IsPopupOpen("", ImGuiPopupFlags_AnyPopupId | ImGuiPopupFlags_AnyPopupLevel), m_trace.popup_frames,
             m_trace.popup_shown, "popup shown", "popup gone");
        std::fflush(stderr);
    }

    bool pressed(int key) const { return std::find(m_pressed_keys.begin(), m_pressed_keys.end(), key) != m_pressed_keys.end(); }

    bool any_key_down() const {
        for (int key : {GLFW_KEY_W, GLFW_KEY_A, GLFW_KEY_S, GLFW_KEY_D, GLFW_KEY_Q, GLFW_KEY_E})
            if (glfwGetKey(m_window, key) == GLFW_PRESS) return true;
        return false;
    }

    /// Takes the worker's newest image, if any; returns whether the picture changed.
    bool update_frame() {
        if (!m_worker.take_frame(m_frame)) {
            if (m_exposure == m_shown_exposure) return false;
            upload_image();
            return true;
        }
        if (m_frame.job == m_job && m_first_change_frame_pending) {
            m_last_response_ms = std::chrono::duration<double, std::milli>(Clock::now() - m_change_time).count();
            if (m_scene_shown) {  // not a scene's first appearance
                if (m_response_ms.size() >= 100000) m_response_ms.erase(m_response_ms.begin(), m_response_ms.begin() + 50000);
                m_response_ms.push_back(m_last_response_ms);
            }
            if (!m_scene_shown) {
                // The worker has dropped the previous scene for this one: give what it freed back to the
                // system, or glibc keeps it in the arenas of every thread that ever rendered (and the resident
                // size would rise with each larger scene visited and never fall).
                malloc_trim(0);
            }
            m_scene_shown = true;
            m_first_change_frame_pending = false;
        }
        upload_image();
        if (m_frame.spp > 0 && m_frame.spp != m_last_plotted_spp) {
            m_last_plotted_spp = m_frame.spp;
            m_error_history.push_back(static_cast<float>(m_frame.relative_error));
            m_rate_history.push_back(static_cast<float>(m_frame.samples_per_second * 1e-6));
            while (m_error_history.size() > 200) m_error_history.pop_front();
            while (m_rate_history.size() > 200) m_rate_history.pop_front();
        }
        if (m_frame.object_ids != m_overlay_ids) rebuild_overlay();
        update_relmse();
        if (!m_frame.error.empty() && m_frame.error != m_shown_worker_error) {
            m_shown_worker_error = m_frame.error;
            fail("rendering stopped: " + m_frame.error);
        }
        return true;
    }

    void upload_image() {
        if (m_ref && m_ref_exposure != m_exposure) upload_reference();
        if (!m_frame.rgb) return;
        m_shown_exposure = m_exposure;
        tonemap_srgb8(*m_frame.rgb, m_exposure, m_display);
        glBindTexture(GL_TEXTURE_2D, m_image_texture);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        // A preview is a reduced image: the texture is that small and the quad enlarges it (nearest filter).
        int w = m_frame.image_width, h = m_frame.image_height;
        if (m_texture_w != w || m_texture_h != h) {
            m_texture_w = w;
            m_texture_h = h;
            glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, w, h, 0, GL_RGB, GL_UNSIGNED_BYTE, m_display.data());
        } else {
            glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE, m_display.data());
        }
    }

    /// An outline around the selected object, and a light tint over it, from the worker's object-id image.
    void rebuild_overlay() {
        m_overlay_ids = m_frame.object_ids;
        m_overlay_valid = false;
        if (!m_overlay_ids || !m_selected || m_overlay_ids->size() != static_cast<size_t>(m_frame.width) * m_frame.height)
            return;
        const int w = m_frame.width, h = m_frame.height;
        const std::vector<ObjectRef>& ids = *m_overlay_ids;
        std::vector<uint8_t> rgba(static_cast<size_t>(w) * h * 4, 0);
        auto selected_at = [&](int x, int y) {
            x = std::clamp(x, 0, w - 1);
            y = std::clamp(y, 0, h - 1);
            return ids[static_cast<size_t>(y) * w + x] == *m_selected;
        };
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                if (!selected_at(x, y)) continue;
                bool edge = false;
                for (int d = 1; d <= 2 && !edge; ++d)
                    edge = !selected_at(x - d, y) || !selected_at(x + d, y) || !selected_at(x, y - d) || !selected_at(x, y + d);
                uint8_t* p = rgba.data() + (static_cast<size_t>(y) * w + x) * 4;
                p[0] = 255;
                p[1] = edge ? 160 : 200;
                p[2] = edge ? 0 : 80;
                p[3] = edge ? 255 : 40;
            }
        glBindTexture(GL_TEXTURE_2D, m_overlay_texture);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
        m_overlay_valid = true;
    }

    /// The part of the window the picture may use: right of the panel (when shown), above the status bar.
    void image_area(ImVec2& min, ImVec2& max) const {
        ImVec2 size = ImGui::GetIO().DisplaySize;
        min = ImVec2(m_show_panel ? std::min(m_panel_width, size.x) : 0.0f, 0.0f);
        max = ImVec2(size.x, std::max(0.0f, size.y - status_bar_height()));
    }

    static float status_bar_height() { return ImGui::GetFrameHeight() + 2.0f * 4.0f; }

    /// Where the image sits in the window: fitted into the image area, centred, aspect kept.
    void image_rect(ImVec2& origin, float& scale) const {
        ImVec2 lo, hi;
        image_area(lo, hi);
        float aw = std::max(hi.x - lo.x, 1.0f), ah = std::max(hi.y - lo.y, 1.0f);
        float w = static_cast<float>(std::max(m_settings.width, 1)), h = static_cast<float>(std::max(m_settings.height, 1));
        scale = std::min(aw / w, ah / h);
        origin = ImVec2(std::floor(lo.x + (aw - w * scale) * 0.5f), std::floor(lo.y + (ah - h * scale) * 0.5f));
    }

    void draw_image() {
        if (m_texture_w == 0 || m_frame.width != m_settings.width || m_frame.height != m_settings.height) return;
        ImVec2 origin;
        float scale;
        image_rect(origin, scale);
        ImVec2 end(origin.x + m_settings.width * scale, origin.y + m_settings.height * scale);
        ImDrawList* dl = ImGui::GetBackgroundDrawList();
        // A preview's last row and column of blocks may be cut by the image edge: show only the covered part.
        ImVec2 uv_max(1.0f, 1.0f);
        if (m_frame.preview_block > 0 && m_texture_w > 0 && m_texture_h > 0) {
            uv_max.x = static_cast<float>(m_settings.width) / (m_frame.preview_block * m_texture_w);
            uv_max.y = static_cast<float>(m_settings.height) / (m_frame.preview_block * m_texture_h);
        }
        auto id = [](GLuint t) { return reinterpret_cast<ImTextureID>(static_cast<intptr_t>(t)); };
        if (split_active()) {
            // A at the left of the divider, the live render at its right, each the same pixels of the picture.
            float u = m_divider, x = origin.x + u * (end.x - origin.x);
            dl->AddImage(id(m_ref_texture), origin, ImVec2(x, end.y), ImVec2(0, 0), ImVec2(u, 1.0f));
            dl->AddImage(id(m_image_texture), ImVec2(x, origin.y), end, ImVec2(u * uv_max.x, 0), uv_max);
            dl->AddLine(ImVec2(x, origin.y), ImVec2(x, end.y), IM_COL32(255, 255, 255, 220), 2.0f);
            dl->AddRectFilled(ImVec2(x - 5, (origin.y + end.y) * 0.5f - 14), ImVec2(x + 5, (origin.y + end.y) * 0.5f + 14),
                              IM_COL32(255, 255, 255, 220), 3.0f);
            char label[160];
            std::snprintf(label, sizeof label, "A: %s", m_ref->label.c_str());
            dl->AddRectFilled(ImVec2(origin.x, origin.y), ImVec2(origin.x + ImGui::CalcTextSize(label).x + 12, origin.y + 22),
                              IM_COL32(0, 0, 0, 160));
            dl->AddText(ImVec2(origin.x + 6, origin.y + 4), IM_COL32(255, 255, 255, 255), label);
            std::snprintf(label, sizeof label, "B: live, %d spp | relMSE(B, A) %s", m_frame.spp, relmse_text().c_str());
            float lw = ImGui::CalcTextSize(label).x + 12;
            dl->AddRectFilled(ImVec2(end.x - lw, origin.y), ImVec2(end.x, origin.y + 22), IM_COL32(0, 0, 0, 160));
            dl->AddText(ImVec2(end.x - lw + 6, origin.y + 4), IM_COL32(255, 255, 255, 255), label);
        } else {
            dl->AddImage(id(m_image_texture), origin, end, ImVec2(0, 0), uv_max);
        }
        if (m_overlay_valid) dl->AddImage(id(m_overlay_texture), origin, end);
    }

    // -----------------------------------------------------------------------------------------------------
    // A/B comparison: a kept image (or a loaded EXR/PFM) against the live render.

    bool split_active() const {
        return m_split && m_ref && m_ref->width == m_settings.width && m_ref->height == m_settings.height &&
               m_frame.width == m_settings.width;
    }

    std::string relmse_text() const {
        if (!m_ref) return "-";
        if (m_ref->width != m_frame.width || m_ref->height != m_frame.height) return "(sizes differ)";
        if (m_relmse_spp == 0) return "-";
        char buf[48];
        std::snprintf(buf, sizeof buf, "%.3g", m_relmse);
        return buf;
    }

    /// Keeps the accumulated image as the reference A.
    void keep_as_reference() {
        if (m_frame.spp == 0 || m_frame.preview_block != 0 || !m_frame.rgb) {
            m_status = "compare: no accumulated sample to keep yet";
            return;
        }
        set_reference(m_frame.rgb, m_frame.width, m_frame.height,
                      (m_scene.name.empty() ? m_scene_arg : m_scene.name) + " at " + std::to_string(m_frame.spp) + " spp");
        m_split = true;
    }

    void set_reference(std::shared_ptr<const std::vector<float>> rgb, int width, int height, std::string label) {
        m_ref = Reference{std::move(rgb), width, height, std::move(label)};
        m_status = "compare: A is " + m_ref->label;
        upload_reference();
        update_relmse();
    }

    void load_reference(const std::string& path) {
        Result<FloatImage> image = load_float_image(path);
        if (!image) {
            fail("compare: " + image.error());
            return;
        }
        int w = image->width, h = image->height;
        set_reference(std::make_shared<const std::vector<float>>(std::move(image->rgb)), w, h, path);
        if (w != m_settings.width || h != m_settings.height)
            m_status = "compare: " + path + " is " + std::to_string(w) + "x" + std::to_string(h) + ", the render " +
                       std::to_string(m_settings.width) + "x" + std::to_string(m_settings.height) + ": no split view";
        m_split = true;
    }

    void upload_reference() {
        if (!m_ref) return;
        m_ref_exposure = m_exposure;
        std::vector<uint8_t> srgb = tonemap_srgb8(*m_ref->rgb, m_exposure);
        glBindTexture(GL_TEXTURE_2D, m_ref_texture);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, m_ref->width, m_ref->height, 0, GL_RGB, GL_UNSIGNED_BYTE, srgb.data());
    }

    /// relMSE of the live render against A (Glint's bench error measure), for the newest accumulated frame.
    void update_relmse() {
        m_relmse_spp = 0;
        if (!m_ref || !m_frame.rgb || m_frame.preview_block != 0 || m_frame.spp == 0) return;
        if (m_ref->width != m_frame.width || m_ref->height != m_frame.height) return;
        m_relmse = image_error(*m_frame.rgb, *m_ref->rgb).relmse;
        m_relmse_spp = m_frame.spp;
    }

    void compare_panel() {
        if (ImGui::Button("Keep as A (B)")) keep_as_reference();
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("Keeps the picture as it is now as the reference A");
        ImGui::SameLine();
        ImGui::BeginDisabled(!m_ref);
        ImGui::Checkbox("split view (C)", &m_split);
        ImGui::EndDisabled();
        ImGui::InputText("##reference", &m_ref_path);
        ImGui::SameLine();
        if (ImGui::Button("Load A (EXR/PFM)")) load_reference(m_ref_path);
        if (m_ref) {
            ImGui::SliderFloat("divider", &m_divider, 0.0f, 1.0f, "%.2f");
            ImGui::TextWrapped("A: %s", m_ref->label.c_str());
            ImGui::Text("relMSE of the live render against A: %s", relmse_text().c_str());
            if (ImGui::IsItemHovered())
                ImGui::SetTooltip("mean over pixels and channels of (B - A)^2 / (A^2 + 0.01), as glint bench error measures");
        } else {
            ImGui::TextDisabled("press B to keep the picture as A, then edit and compare");
        }
    }

    /// The pixel under a window position, if it is inside the image.
    std::optional<Vec2> pixel_at(ImVec2 pos) const {
        ImVec2 origin;
        float scale;
        image_rect(origin, scale);
        Vec2 p((pos.x - origin.x) / scale, (pos.y - origin.y) / scale);
        if (p.x < 0 || p.y < 0 || p.x >= m_settings.width || p.y >= m_settings.height) return std::nullopt;
        return p;
    }

    /// The closest hit of the pinhole ray through a pixel, on the UI's own copy of the scene.
    bool pick(Vec2 pixel, Hit* hit, Ray* ray) const {
        Camera cam = make_camera(m_camera, m_settings.width, m_settings.height, m_pick.render_origin);
        *ray = generate_ray(cam, pixel, Vec2(0.5f), 0.0f);
        ray->origin = cam.origin;
        ray->time = cam.shutter_open;
        return m_pick.intersect(*ray, 0.0f, infinity, hit);
    }

    void click(Vec2 pixel, bool ctrl) {
        Hit hit;
        Ray ray;
        bool found = pick(pixel, &hit, &ray);
        if (ctrl) {
            if (!found) {
                m_status = "focus: nothing under the cursor";
                return;
            }
            Vec3 forward = normalize(to_float(m_camera.look_at - m_camera.look_from));
            float distance = dot(ray.at(hit.t) - ray.origin, forward);  // both in render space
            if (distance > 0.0f) {
                m_camera.focus_distance = distance;
                m_status = "focus distance set to " + std::to_string(distance);
                submit(true);
            }
            return;
        }
        if (!found) {
            m_selected.reset();
            m_status = "selection cleared";
        } else {
            m_selected = m_pick.object_of(hit);
            if (m_pick.is_medium_hit(hit)) m_selected->instance = no_object;  // media have no outline
            const Object& o = m_scene.groups[m_selected->group].objects[m_selected->object];
            m_status = "selected object " + std::to_string(m_selected->object) + " of group '" +
                       m_scene.groups[m_selected->group].name + "', material " + std::to_string(o.material);
        }
        rebuild_overlay();
    }

    void handle_input(float dt) {
        ImGuiIO& io = ImGui::GetIO();
        CameraInput in;
        if (!io.WantCaptureKeyboard) {
            auto down = [&](int key) {
                bool chord = std::find(m_chord_keys.begin(), m_chord_keys.end(), key) != m_chord_keys.end();
                return (glfwGetKey(m_window, key) == GLFW_PRESS && !chord) || pressed(key);
            };
            in.forward = down(GLFW_KEY_W);
            in.back = down(GLFW_KEY_S);
            in.left = down(GLFW_KEY_A);
            in.right = down(GLFW_KEY_D);
            in.down = down(GLFW_KEY_Q) && !m_quit_requested;
            in.up = down(GLFW_KEY_E);
            bool ctrl = io.KeyCtrl || glfwGetKey(m_window, GLFW_KEY_LEFT_CONTROL) == GLFW_PRESS ||
                        glfwGetKey(m_window, GLFW_KEY_RIGHT_CONTROL) == GLFW_PRESS;
            if (ctrl) in.forward = in.back = in.left = in.right = in.down = in.up = false;  // Ctrl+S, Ctrl+Q, ...
            in.fast = down(GLFW_KEY_LEFT_SHIFT) || down(GLFW_KEY_RIGHT_SHIFT);
            if (pressed(GLFW_KEY_TAB)) m_controller.toggle_mode();
            if (pressed(GLFW_KEY_R) && in.fast) {
                reset_render_settings();
            } else if (pressed(GLFW_KEY_R)) {
                m_camera = m_scene.camera;
                m_controller.reset(m_camera);
                m_status = "camera reset to the scene's";
                submit(true);
            }
            if (pressed(GLFW_KEY_HOME) || pressed(GLFW_KEY_END)) {
                const auto& all = builtin_scenes();
                open_scene(std::string(pressed(GLFW_KEY_HOME) ? all.front().name : all.back().name));
            }
            if (pressed(GLFW_KEY_F12)) save_screenshot();
            if (pressed(GLFW_KEY_F1)) m_show_help = !m_show_help;
            if (pressed(GLFW_KEY_F2)) m_show_panel = !m_show_panel;
            if (pressed(GLFW_KEY_B)) keep_as_reference();
            if (pressed(GLFW_KEY_PAGE_DOWN) || pressed(GLFW_KEY_PAGE_UP)) step_builtin_scene(pressed(GLFW_KEY_PAGE_DOWN) ? 1 : -1);
            if (pressed(GLFW_KEY_C) && m_ref) m_split = !m_split;
            for (ImWchar c : io.InputQueueCharacters)
                if (c == '?') m_show_help = !m_show_help;
            if (pressed(GLFW_KEY_ESCAPE)) m_show_help = false;
            if (m_save_requested) {
                m_save_requested = false;
                save_scene();
            }
            if (m_quit_requested) {
                m_quit_requested = false;
                if (m_dirty && !m_quit_confirmed)
                    m_confirm_quit = true;  // asked in draw_quit_dialog()
                else
                    glfwSetWindowShouldClose(m_window, GLFW_TRUE);
            }
        }
        ImVec2 mouse = io.MousePos;
        if (!io.WantCaptureMouse) {
            if (ImGui::IsMouseClicked(ImGuiMouseButton_Left)) {
                ImVec2 origin;
                float scale;
                image_rect(origin, scale);
                float divider_x = origin.x + m_divider * m_settings.width * scale;
                if (split_active() && std::fabs(mouse.x - divider_x) <= 8.0f && mouse.y >= origin.y &&
                    mouse.y <= origin.y + m_settings.height * scale) {
                    m_dragging_divider = true;  // the divider, not the picture
                } else {
                    m_left_press = mouse;
                    m_left_dragging = false;
                    m_left_pressed_on_image = true;
                }
            }
            if (io.MouseWheel != 0.0f) in.scroll = io.MouseWheel;
        }
        if (m_dragging_divider) {
            if (ImGui::IsMouseDown(ImGuiMouseButton_Left)) {
                ImVec2 origin;
                float scale;
                image_rect(origin, scale);
                m_divider = std::clamp((mouse.x - origin.x) / std::max(m_settings.width * scale, 1.0f), 0.0f, 1.0f);
            } else {
                m_dragging_divider = false;
            }
        }
        if (!ImGui::IsMouseDown(ImGuiMouseButton_Left) && !ImGui::IsMouseReleased(ImGuiMouseButton_Left))
            m_left_pressed_on_image = false;
        if (m_left_pressed_on_image && ImGui::IsMouseDown(ImGuiMouseButton_Left)) {
            float dx = mouse.x - m_left_press.x, dy = mouse.y - m_left_press.y;
            if (dx * dx + dy * dy > 16.0f) m_left_dragging = true;
            if (m_left_dragging && m_controller.mode() == CameraController::Mode::orbit) {
                in.orbiting = true;
                in.mouse_delta = Vec2(io.MouseDelta.x, io.MouseDelta.y);
            }
        }
        if (m_left_pressed_on_image && ImGui::IsMouseReleased(ImGuiMouseButton_Left)) {
            if (!m_left_dragging)
                if (std::optional<Vec2> px = pixel_at(mouse)) click(*px, io.KeyCtrl);
            m_left_pressed_on_image = false;
        }
        if (!io.WantCaptureMouse && ImGui::IsMouseDown(ImGuiMouseButton_Right) && m_controller.mode() == CameraController::Mode::fly) {
            in.looking = true;
            in.mouse_delta = Vec2(io.MouseDelta.x, io.MouseDelta.y);
        }
        if (m_controller.update(in, std::min(dt, 0.1f), m_camera)) submit(true);
        m_key_event = !m_pressed_keys.empty();
        m_pressed_keys.clear();
    }

    /// The panel, docked at the left edge from the top to the status bar: resizable by its right edge,
    /// hidden and shown with F2; the picture uses the rest of the window.
    void draw_panels() {
        if (!m_show_panel) return;
        ImVec2 display = ImGui::GetIO().DisplaySize;
        float height = std::max(display.y - status_bar_height(), 50.0f);
        float max_width = std::max(display.x * 0.7f, 240.0f);
        m_panel_width = std::clamp(m_panel_width, 240.0f, max_width);
        ImGui::SetNextWindowPos(ImVec2(0, 0), ImGuiCond_Always);
        ImGui::SetNextWindowSize(ImVec2(m_panel_width, height), ImGuiCond_Always);
        ImGui::SetNextWindowSizeConstraints(ImVec2(240.0f, height), ImVec2(max_width, height));
        if (ImGui::Begin("Glint (F2 hides this panel)", nullptr,
                         ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoBringToFrontOnFocus)) {
            ImGui::PushItemWidth(-150.0f);  // room for the labels
            if (ImGui::CollapsingHeader("Scene", ImGuiTreeNodeFlags_DefaultOpen)) scene_panel();
            if (ImGui::CollapsingHeader("Camera", ImGuiTreeNodeFlags_DefaultOpen)) camera_panel();
            if (ImGui::CollapsingHeader("Object and material", ImGuiTreeNodeFlags_DefaultOpen)) material_panel();
            if (ImGui::CollapsingHeader("Render", ImGuiTreeNodeFlags_DefaultOpen)) render_panel();
            if (ImGui::CollapsingHeader("Compare A/B", ImGuiTreeNodeFlags_DefaultOpen)) compare_panel();
            if (ImGui::CollapsingHeader("Stats", ImGuiTreeNodeFlags_DefaultOpen)) stats_panel();
            ImGui::PopItemWidth();
        }
        m_panel_width = ImGui::GetWindowWidth();  // after a drag of its edge
        ImGui::End();
    }

    void scene_panel() {
        std::string current = m_scene.name.empty() ? m_scene_arg : m_scene.name;
        if (ImGui::BeginCombo("built-in", current.c_str())) {
            for (const BuiltinScene& b : builtin_scenes()) {
                std::string name(b.name);
                if (ImGui::Selectable(name.c_str(), name == m_scene.name)) open_scene(name);
                if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", std::string(b.description).c_str());
            }
            ImGui::EndCombo();
        }
        bool enter = ImGui::InputText("##path", &m_path_input, ImGuiInputTextFlags_EnterReturnsTrue);
        ImGui::SameLine();
        if (ImGui::Button("Open JSON") || enter) open_scene(m_path_input);
        ImGui::InputText("##save", &m_save_path);
        ImGui::SameLine();
        if (ImGui::Button(m_dirty ? "Save scene* (Ctrl+S)" : "Save scene (Ctrl+S)")) save_scene();
        if (ImGui::IsItemHovered())
            ImGui::SetTooltip("Writes the scene as edited (camera, materials, render settings) to the file named at the left");
    }

    void camera_panel() {
        bool changed = false;
        const float drag_speed = 0.05f;
        changed |= ImGui::DragScalarN("look from", ImGuiDataType_Double, &m_camera.look_from.x, 3, drag_speed, nullptr, nullptr, "%.3f");
        changed |= ImGui::DragScalarN("look at", ImGuiDataType_Double, &m_camera.look_at.x, 3, drag_speed, nullptr, nullptr, "%.3f");
        changed |= ImGui::SliderFloat("vfov", &m_camera.vfov, 1.0f, 150.0f, "%.1f deg");
        changed |= ImGui::SliderFloat("aperture", &m_camera.defocus_angle, 0.0f, 20.0f, "%.2f deg");
        changed |= ImGui::DragFloat("focus distance", &m_camera.focus_distance, 0.05f, 0.01f, 1e6f, "%.3f");
        changed |= ImGui::SliderFloat("shutter open", &m_camera.shutter_open, 0.0f, 1.0f);
        changed |= ImGui::SliderFloat("shutter close", &m_camera.shutter_close, 0.0f, 1.0f);
        // One short line (the panel's layout stays put at any width); F1 lists every key.
        ImGui::TextDisabled("%s mode (Tab), speed %.3g (scroll)", m_controller.mode() == CameraController::Mode::fly ? "fly" : "orbit",
                            m_controller.speed());
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("Ctrl+click on the picture: focus there. F1: every key");
        if (changed) {
            // Keep values a camera can use; the BVH's motion bounds cover shutter times in [0, 1].
            m_camera.focus_distance = std::max(m_camera.focus_distance, 1e-3f);
            m_camera.shutter_close = std::max(m_camera.shutter_close, m_camera.shutter_open);
            if (m_camera.look_at == m_camera.look_from) m_camera.look_at.z += 1e-3;
            submit(true);
        }
    }

    void material_panel() {
        if (!m_selected) {
            ImGui::TextDisabled("click an object in the image to select it");
            return;
        }
        Object& object = m_scene.groups[m_selected->group].objects[m_selected->object];
        MaterialDesc& md = m_scene.materials[object.material];
        Material& m = md.params;
        TextureDesc& td = m_scene.textures[m.texture];
        Texture& t = td.params;
        int sharing = 0;
        for (const Group& g : m_scene.groups)
            for (const Object& o : g.objects) sharing += o.material == object.material;
        ImGui::Text("group '%s', object %u, material %u%s", m_scene.groups[m_selected->group].name.c_str(),
                    m_selected->object, object.material, sharing > 1 ? " (shared)" : "");
        bool changed = false;
        int type = static_cast<int>(m.type);
        if (ImGui::Combo("type", &type, material_type_names, material_type_count)) {
            m.type = static_cast<MaterialType>(type);
            changed = true;
        }
        const char* colour_label = m.type == MaterialType::diffuse_light ? "emission" : "albedo";
        if (m.type != MaterialType::dielectric) {
            switch (t.type) {
                case TextureType::solid:
                    if (m.type == MaterialType::diffuse_light)
                        changed |= ImGui::DragFloat3(colour_label, &t.color.x, 0.05f, 0.0f, 1000.0f);
                    else
                        changed |= ImGui::ColorEdit3(colour_label, &t.color.x, ImGuiColorEditFlags_Float);
                    break;
                case TextureType::checker:
                    changed |= ImGui::DragFloat("checker scale", &t.scale, 0.005f, 1e-3f, 1e4f);
                    changed |= ImGui::ColorEdit3("even", &t.even.x, ImGuiColorEditFlags_Float);
                    changed |= ImGui::ColorEdit3("odd", &t.odd.x, ImGuiColorEditFlags_Float);
                    break;
                case TextureType::noise: changed |= ImGui::DragFloat("noise scale", &t.scale, 0.01f, 1e-3f, 1e3f); break;
                case TextureType::image: ImGui::TextDisabled("image texture: %s", td.image_path.c_str()); break;
            }
        }
        if (m.type == MaterialType::metal) changed |= ImGui::SliderFloat("fuzz", &m.fuzz, 0.0f, 1.0f);
        if (m.type == MaterialType::dielectric) changed |= ImGui::SliderFloat("refractive index", &m.eta, 0.2f, 3.0f);
        if (m.type == MaterialType::diffuse_light) changed |= ImGui::Checkbox("two-sided", &m.two_sided);
        if (object.density > 0.0f &&
            ImGui::DragFloat("medium density", &object.density, object.density * 0.01f, 1e-6f, 1e3f, "%.6f",
                             ImGuiSliderFlags_Logarithmic)) {
            object.density = std::max(object.density, 1e-6f);  // a medium stays a medium
            changed = true;
        }
        if (changed) {
            t.scale = std::max(t.scale, 1e-3f);
            m.eta = std::max(m.eta, 1e-3f);
            submit(false);  // tables only: nothing is rebuilt
        }
    }

    void render_panel() {
        bool changed = false;
        // The render size: typed (applied when the field is left), or following the picture's room in the window.
        if (!m_size_editing) m_size_input = {m_settings.width, m_settings.height};
        ImGui::BeginDisabled(m_follow_window);
        ImGui::InputInt2("render size", m_size_input.data());
        m_size_editing = ImGui::IsItemActive();
        if (ImGui::IsItemDeactivatedAfterEdit()) changed |= set_render_size(m_size_input[0], m_size_input[1]);
        ImGui::EndDisabled();
        if (ImGui::Checkbox("render size follows the window", &m_follow_window) && m_follow_window) m_area_changed = Clock::now();
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("Off: the render keeps its size and is scaled to fit. On: it takes the picture's room in pixels");
        changed |= ImGui::InputInt("spp target (0 = none)", &m_spp_target);
        changed |= ImGui::SliderInt("max depth", &m_settings.max_depth, 1, 100);
        int integrator = static_cast<int>(m_settings.integrator), sampler = static_cast<int>(m_settings.sampler);
        if (ImGui::Combo("estimator", &integrator, integrator_names, 2)) {
            m_settings.integrator = static_cast<Integrator>(integrator);
            changed = true;
        }
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("nee: light sampling with MIS; books: the books' own estimator");
        if (ImGui::Combo("sampler", &sampler, sampler_names, 2)) {
            m_settings.sampler = static_cast<SamplerKind>(sampler);
            changed = true;
        }
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("random: independent numbers; sobol: Owen-scrambled Sobol points");
        ImGui::InputFloat("noise target", &m_noise_target, 0.0f, 0.0f, "%.4f");
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("Mean relative standard error to aim for; the statistics show the time left to reach it");
        m_noise_target = std::clamp(m_noise_target, 1e-4f, 10.0f);
        if (ImGui::Checkbox("adaptive: stop pixels below the target", &m_adaptive)) changed = true;
        float threshold = m_adaptive ? m_noise_target : 0.0f;
        if (threshold != m_settings.noise_threshold) {
            m_settings.noise_threshold = threshold;
            changed = true;
        }
        changed |= ImGui::SliderInt("threads", &m_threads, 1, std::max(2, 2 * ThreadPool::hardware_threads()));
        int seed = static_cast<int>(m_settings.seed);
        if (ImGui::InputInt("seed", &seed)) {
            m_settings.seed = static_cast<uint64_t>(std::max(seed, 0));
            changed = true;
        }
        if (ImGui::Checkbox("paused", &m_paused)) changed = true;
        ImGui::SliderFloat("exposure", &m_exposure, 0.05f, 20.0f, "%.2f", ImGuiSliderFlags_Logarithmic);
        if (ImGui::Button("Save screenshot (F12)")) save_screenshot();
        if (changed) {
            m_spp_target = std::max(m_spp_target, 0);
            m_threads = std::max(m_threads, 1);
            submit(false);
        }
    }

    /// A new render size, within 1..8192 per side; false when it is the same.
    bool set_render_size(int w, int h) {
        w = std::clamp(w, 1, 8192);
        h = std::clamp(h, 1, 8192);
        if (w == m_settings.width && h == m_settings.height) return false;
        m_settings.width = w;
        m_settings.height = h;
        m_status = "render size " + std::to_string(w) + " x " + std::to_string(h);
        return true;
    }

    /// With "follows the window": once the picture's room has kept one size for 300 ms, render at that size.
    void follow_window() {
        if (!m_follow_window) return;
        ImVec2 lo, hi;
        image_area(lo, hi);
        int w = std::max(1, static_cast<int>(hi.x - lo.x)), h = std::max(1, static_cast<int>(hi.y - lo.y));
        if (w != m_area_w || h != m_area_h) {
            m_area_w = w;
            m_area_h = h;
            m_area_changed = Clock::now();
            return;
        }
        if (Clock::now() - m_area_changed >= std::chrono::milliseconds(300) && set_render_size(w, h)) submit(true);
    }

    void stats_panel() {
        ImGui::Text("samples per pixel: %d%s", m_frame.spp,
                    m_frame.preview_block ? (" (preview 1/" + std::to_string(m_frame.preview_block) + ")").c_str() : "");
        ImGui::Text("samples/s: %.3g   rays/s: %.3g", m_frame.samples_per_second, m_frame.rays_per_second);
        ImGui::Text("since last change: %.1f s%s", m_frame.seconds, m_frame.idle ? (m_paused ? " (paused)" : " (done)") : "");
        ImGui::Text("noise (mean rel. std. error): %.4f", m_frame.spp >= 2 ? m_frame.relative_error : 0.0);
        // The error falls as 1 / sqrt(samples): the time so far times (error / target)^2 - 1 is what is left.
        if (m_frame.spp >= 2 && m_frame.relative_error > 0.0) {
            double left = m_frame.seconds * ((m_frame.relative_error / m_noise_target) * (m_frame.relative_error / m_noise_target) - 1.0);
            if (left <= 0.0)
                ImGui::Text("noise target %.4f reached", m_noise_target);
            else
                ImGui::Text("time to noise %.4f: about %.0f s", m_noise_target, left);
        }
        if (m_settings.noise_threshold > 0.0f)
            ImGui::Text("adaptive: %zu of %d pixels stopped", m_frame.converged_pixels, m_settings.width * m_settings.height);
        ImGui::Text("dropped (non-finite) %llu, negative %llu, self-hits %llu",
                    static_cast<unsigned long long>(m_frame.dropped_samples),
                    static_cast<unsigned long long>(m_frame.negative_samples),
                    static_cast<unsigned long long>(m_frame.self_hits));
        ImGui::Text("last response: %.1f ms; UI loop %.0f fps, redraws %.0f/s", m_last_response_ms, m_loop_fps, m_redraw_fps);
        std::vector<float> err(m_error_history.begin(), m_error_history.end());
        std::vector<float> rate(m_rate_history.begin(), m_rate_history.end());
        ImGui::PlotLines("noise", err.data(), static_cast<int>(err.size()), 0, nullptr, 0.0f, FLT_MAX, ImVec2(0, 50));
        ImGui::PlotLines("Msamples/s", rate.data(), static_cast<int>(rate.size()), 0, nullptr, 0.0f, FLT_MAX, ImVec2(0, 40));
    }

    void draw_help() {
        ImVec2 size = ImGui::GetIO().DisplaySize;
        ImGui::SetNextWindowPos(ImVec2(size.x * 0.5f, size.y * 0.5f), ImGuiCond_Always, ImVec2(0.5f, 0.5f));
        ImGui::Begin("Keys (F1 or ? to close)", &m_show_help, ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoCollapse);
        const char* rows[][2] = {
            {"W / A / S / D", "move forward / left / back / right"},
            {"Q / E", "move down / up"},
            {"Shift", "move four times faster"},
            {"scroll", "change the move speed"},
            {"right drag", "look around (fly mode)"},
            {"left drag", "orbit around the look-at point (orbit mode)"},
            {"Tab", "switch between fly and orbit"},
            {"click", "select the object under the cursor"},
            {"Ctrl + click", "focus on the surface under the cursor"},
            {"R", "reset to the scene's camera"},
            {"Shift + R", "reset the render settings to the start-up ones"},
            {"F12", "save a screenshot (PNG and linear EXR)"},
            {"F1 or ?", "show or hide this help"},
            {"F2", "hide or show the panel"},
            {"Page Down / Up", "next / previous built-in scene"},
            {"Home / End", "first / last built-in scene"},
            {"B", "keep the picture as the reference A"},
            {"C", "split view: A at the left of the divider (drag it), the live render at the right"},
            {"Ctrl + Z", "undo (camera, material and render-setting edits; 256 steps)"},
            {"Ctrl + Shift + Z", "redo (or Ctrl + Y)"},
            {"Ctrl + S", "save the scene as edited"},
            {"Ctrl + Q", "quit"},
        };
        for (auto& row : rows) {
            ImGui::TextUnformatted(row[0]);
            ImGui::SameLine(140);
            ImGui::TextUnformatted(row[1]);
        }
        ImGui::End();
    }

    /// One line across the bottom of the window, never over the picture or the panel: the scene, the
    /// samples and the last message, cut to the width with "..." and shown whole, wrapped, on hover.
    void draw_status() {
        ImVec2 size = ImGui::GetIO().DisplaySize;
        float h = status_bar_height();
        ImGui::SetNextWindowPos(ImVec2(0, size.y - h), ImGuiCond_Always);
        ImGui::SetNextWindowSize(ImVec2(size.x, h), ImGuiCond_Always);
        ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(8.0f, 4.0f));
        ImGui::Begin("##status", nullptr,
                     ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoMove |
                         ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoNav | ImGuiWindowFlags_NoScrollWithMouse);
        std::string text = (m_scene.name.empty() ? m_scene_arg : m_scene.name) + " | " + std::to_string(m_frame.spp) + " spp" +
                           (m_dirty ? " | edited" : "") + " | " + m_status;
        float avail = ImGui::GetContentRegionAvail().x;
        std::string shown = text;
        if (ImGui::CalcTextSize(shown.c_str()).x > avail) {
            // The longest prefix that fits with "..." after it (binary search on the byte count).
            size_t lo = 0, hi = text.size();
            while (lo < hi) {
                size_t mid = (lo + hi + 1) / 2;
                if (ImGui::CalcTextSize((text.substr(0, mid) + "...").c_str()).x <= avail)
                    lo = mid;
                else
                    hi = mid - 1;
            }
            shown = text.substr(0, lo) + "...";
        }
        bool error = m_status.rfind("error", 0) == 0 || m_status.find("failed") != std::string::npos;
        if (error) ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.45f, 0.4f, 1.0f));
        ImGui::TextUnformatted(shown.c_str());
        if (error) ImGui::PopStyleColor();
        if (ImGui::IsWindowHovered() && shown != text) {
            ImGui::BeginTooltip();
            ImGui::PushTextWrapPos(std::min(size.x * 0.9f, 900.0f));
            ImGui::TextUnformatted(text.c_str());
            ImGui::PopTextWrapPos();
            ImGui::EndTooltip();
        }
        ImGui::End();
        ImGui::PopStyleVar();
    }

    /// Writes the scene as it is now (camera, materials, densities, render settings) as a JSON scene file,
    /// through a temporary file and a rename, on the writer thread: `glint render` of it gives the image the
    /// viewer shows. Returns the write's ticket (0 when nothing was queued).
    uint64_t save_scene() {
        if (m_save_path.empty()) {
            fail("save: no file name (the field beside the Save button)");
            return 0;
        }
        Scene out = m_scene;
        out.camera = m_camera;
        out.defaults.width = m_settings.width;
        out.defaults.height = m_settings.height;
        if (m_spp_target > 0) out.defaults.samples_per_pixel = m_spp_target;
        out.defaults.max_depth = m_settings.max_depth;
        out.defaults.seed = m_settings.seed;
        out.defaults.integrator = integrator_names[static_cast<int>(m_settings.integrator)];
        out.defaults.sampler = sampler_names[static_cast<int>(m_settings.sampler)];
        out.generator = {{"program", std::string("glint ") + GLINT_VERSION}, {"saved_from", m_scene_arg}, {"saved_at", local_timestamp()}};
        std::string text = scene_to_json(out);
        std::string path = m_save_path;
        uint64_t ticket = m_writer.write("scene", [path, bytes = std::vector<uint8_t>(text.begin(), text.end())]() -> Status {
            return write_file_atomic(path, bytes);
        });
        m_saves[ticket] = {path, m_edits};
        m_status = "saving the scene to " + path;
        return ticket;
    }

    /// What the writer thread finished since the last frame: status line, and the unsaved-edits mark.
    void collect_writes() {
        for (FileWriter::Done& d : m_writer.take_done()) finish_write(d);
    }

    void finish_write(const FileWriter::Done& d) {
        auto save = m_saves.find(d.ticket);
        if (save != m_saves.end()) {
            if (d.status) {
                // Edits made while the file was being written are not in it.
                if (save->second.edits == m_edits) m_dirty = false;
                m_status = "saved the scene to " + save->second.path;
                std::fprintf(stderr, "glint: %s\n", m_status.c_str());
            } else {
                fail("save: " + d.status.error());
            }
            m_saves.erase(save);
            return;
        }
        auto shot = m_shots.find(d.ticket);
        if (shot != m_shots.end()) {
            if (d.status) {
                m_status = "saved " + shot->second;
                std::fprintf(stderr, "glint: %s\n", m_status.c_str());
            } else {
                fail("screenshot failed: " + d.status.error());
            }
            m_shots.erase(shot);
        }
    }

    /// Asks before quitting with unsaved edits.
    void draw_quit_dialog() {
        if (m_confirm_quit) {
            ImGui::OpenPopup("Unsaved edits");
            m_confirm_quit = false;
        }
        ImVec2 size = ImGui::GetIO().DisplaySize;
        ImGui::SetNextWindowPos(ImVec2(size.x * 0.5f, size.y * 0.5f), ImGuiCond_Always, ImVec2(0.5f, 0.5f));
        if (ImGui::BeginPopupModal("Unsaved edits", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
            ImGui::Text("The scene has edits that are not saved.");
            ImGui::Text("Save them to %s?", m_save_path.c_str());
            if (ImGui::Button("Save and quit")) {
                // Quits only once the file is written: on failure the window stays, with the error shown.
                if (uint64_t ticket = save_scene()) {
                    FileWriter::Done d = m_writer.wait(ticket);
                    collect_writes();
                    if (d.status) {
                        m_quit_confirmed = true;
                        glfwSetWindowShouldClose(m_window, GLFW_TRUE);
                    }
                }
                ImGui::CloseCurrentPopup();
            }
            ImGui::SameLine();
            if (ImGui::Button("Quit without saving")) {
                m_quit_confirmed = true;
                glfwSetWindowShouldClose(m_window, GLFW_TRUE);
                ImGui::CloseCurrentPopup();
            }
            ImGui::SameLine();
            if (ImGui::Button("Cancel")) ImGui::CloseCurrentPopup();
            ImGui::EndPopup();
        }
    }

    /// Writes the current accumulated image as PNG (display exposure) and EXR (linear) beside it, on the
    /// writer thread (the pixels are taken now).
    void save_screenshot() {
        if (m_frame.spp == 0 || m_frame.preview_block != 0) {
            m_status = "screenshot: no accumulated sample yet";
            return;
        }
        std::string dir = m_options.screenshot_dir.empty() ? "." : m_options.screenshot_dir;
        std::string png = dir + "/" + screenshot_name(m_scene.name.empty() ? "scene" : m_scene.name, m_frame.spp, local_timestamp());
        std::string exr = png.substr(0, png.size() - 4) + ".exr";
        int w = m_frame.width, h = m_frame.height;
        uint64_t ticket = m_writer.write(
            "screenshot", [png, exr, w, h, srgb = tonemap_srgb8(*m_frame.rgb, m_exposure), rgb = m_frame.rgb,
                           text = app::image_provenance(m_scene_arg, m_settings, m_frame.spp, m_dirty)]() -> Status {
                Status a = save_png(png, w, h, srgb, text);
                if (!a) return a;
                return save_exr(exr, w, h, *rgb);
            });
        m_shots[ticket] = png + " and .exr";
        m_status = "saving " + png;
    }

    int finish_exit_after_spp() {
        if (m_options.screenshot.empty()) return 0;
        Result<ImageFormat> format = image_format_of(m_options.screenshot);
        Status s = *format == ImageFormat::png
                       ? save_png(m_options.screenshot, m_frame.width, m_frame.height, tonemap_srgb8(*m_frame.rgb, m_exposure),
                                  app::image_provenance(m_scene_arg, m_settings, m_frame.spp, m_dirty))
                   : *format == ImageFormat::exr ? save_exr(m_options.screenshot, m_frame.width, m_frame.height, *m_frame.rgb)
                       : save_pfm(m_options.screenshot, m_frame.width, m_frame.height, *m_frame.rgb);
        if (!s) {
            std::fprintf(stderr, "glint: error: %s\n", s.error().c_str());
            return 1;
        }
        std::fprintf(stderr, "glint: wrote %s at %d spp\n", m_options.screenshot.c_str(), m_frame.spp);
        return 0;
    }

    ViewerOptions m_options;
    GLFWwindow* m_window;
    Scene m_scene;
    std::string m_scene_arg;
    CompiledScene m_pick;  ///< the UI's own copy, for picking; the worker has another
    std::shared_ptr<CompiledScene> m_render_scene;
    RenderWorker m_worker;
    FileWriter m_writer;  ///< screenshots and saved scenes, written off the UI thread
    struct PendingSave {
        std::string path;
        uint64_t edits = 0;  ///< m_edits when the scene was taken
    };
    std::map<uint64_t, PendingSave> m_saves;  ///< by the writer's ticket
    std::map<uint64_t, std::string> m_shots;
    uint64_t m_edits = 0;  ///< counts submitted changes
    CameraController m_controller;
    CameraDesc m_camera;
    RenderSettings m_settings;
    int m_spp_target = 0;
    int m_threads = 2;
    bool m_paused = false;
    float m_exposure = 1.0f, m_shown_exposure = 1.0f;
    float m_noise_target = 0.02f;  ///< the noise the statistics estimate the time to
    bool m_adaptive = false;  ///< adaptive sampling at m_noise_target
    uint64_t m_job = 0;
    DisplayFrame m_frame;
    std::vector<uint8_t> m_display;
    GLuint m_image_texture = 0, m_overlay_texture = 0, m_ref_texture = 0;
    struct Reference {
        std::shared_ptr<const std::vector<float>> rgb;  ///< linear, as frames are
        int width = 0, height = 0;
        std::string label;
    };
    std::optional<Reference> m_ref;  ///< A of the A/B comparison
    bool m_split = false;
    float m_divider = 0.5f;  ///< where A ends, as a fraction of the picture's width
    bool m_dragging_divider = false;
    float m_ref_exposure = 1.0f;
    double m_relmse = 0.0;
    int m_relmse_spp = 0;
    std::string m_ref_path = "reference.exr";
    int m_texture_w = 0, m_texture_h = 0;
    std::optional<ObjectRef> m_selected;
    std::shared_ptr<const std::vector<ObjectRef>> m_overlay_ids;
    bool m_overlay_valid = false;
    std::string m_status;
    std::string m_path_input = "scene.json";
    std::deque<float> m_error_history, m_rate_history;
    int m_last_plotted_spp = 0;
    bool m_show_help = false;
    bool m_show_panel = true;
    bool m_follow_window = false;  ///< the render size follows the picture's room in the window
    std::array<int, 2> m_size_input{0, 0};
    bool m_size_editing = false;
    int m_area_w = 0, m_area_h = 0;
    Clock::time_point m_area_changed{};
    float m_panel_width = 380.0f;
    ImVec2 m_left_press{0, 0};
    bool m_left_dragging = false, m_left_pressed_on_image = false;
    Clock::time_point m_change_time;
    bool m_first_change_frame_pending = false;
    double m_last_response_ms = 0.0;
    Clock::time_point m_last_input{}, m_rate_window_start{};
    int m_last_fb_w = 0, m_last_fb_h = 0;
    std::string m_drawn_status;
    int m_frames = 0, m_redraws = 0;
    double m_loop_fps = 0.0, m_redraw_fps = 0.0, m_loop_fps_min = 1e9;
    std::vector<double> m_response_ms;
    std::vector<int> m_pressed_keys;
    bool m_key_event = false;
    bool m_quit_requested = false;
    bool m_save_requested = false;  ///< Ctrl+S, handled in the frame loop
    bool m_undo_requested = false, m_redo_requested = false;  ///< Ctrl+Z, Ctrl+Shift+Z / Ctrl+Y
    EditHistory<EditState> m_history{256};
    bool m_dirty = false;  ///< edits since the scene was opened or saved
    bool m_confirm_quit = false;  ///< open the unsaved-edits dialog
    bool m_quit_confirmed = false;
    std::string m_save_path;  ///< where Save writes the scene
    std::string m_shown_worker_error;
    std::vector<int> m_chord_keys;  ///< keys pressed with Ctrl and not yet released
    bool m_scene_shown = false;
    struct TraceInput {
        std::array<float, 2> pos{};
        std::array<bool, 5> mouse{};
        std::array<bool, 512> keys{};
        bool operator==(const TraceInput&) const = default;
    };
    struct {
        TraceInput input;
        int frames = 0, panel_frames = 0, popup_frames = 0;
        bool panel_shown = false, popup_shown = false;
        std::string status;
    } m_trace;  ///< what trace_frame reported last
};

}  // namespace

int run_viewer(const ViewerOptions& options) {
    // One malloc arena for the whole viewer, before any thread starts. With glibc's default of one per
    // thread that allocates (render pool, worker, writer, Mesa's), memory freed by one scene stays in the
    // arenas of threads that allocated it, and the resident size drifts up as scenes are visited: a 300 s
    // soak grew 181 -> 201 MB with the default and 167 -> 174 MB (4.4%) with one arena. Rendering allocates
    // nothing per ray, so the shared arena costs no speed where it matters.
    mallopt(M_ARENA_MAX, 1);
    const char* display = std::getenv("DISPLAY");
    const char* wayland = std::getenv("WAYLAND_DISPLAY");
    if ((!display || !*display) && (!wayland || !*wayland)) {
        std::fprintf(stderr,
                     "glint: no display found (DISPLAY is not set); for a headless render use `glint render --scene NAME "
                     "--out FILE.png`, or run the viewer as `xvfb-run glint`\n");
        return 2;
    }
    if (!options.screenshot.empty() && !image_format_of(options.screenshot).ok()) {
        std::fprintf(stderr, "glint: error: %s\n", image_format_of(options.screenshot).error().c_str());
        return 2;
    }
    if (!options.screenshot.empty()) {
        if (Status s = check_writable(options.screenshot); !s) {
            std::fprintf(stderr, "glint: error: %s\n", s.error().c_str());
            return 2;
        }
    }
    if (!glfwInit()) {
        std::fprintf(stderr, "glint: no display found (cannot connect to '%s'); use `glint render` or `xvfb-run glint`\n",
                     display ? display : "");
        return 2;
    }
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    GLFWwindow* window = glfwCreateWindow(options.width, options.height, "Glint", nullptr, nullptr);
    if (!window) {
        std::fprintf(stderr, "glint: cannot open an OpenGL 3.3 window on this display; use `glint render` instead\n");
        glfwTerminate();
        return 2;
    }
    glfwMakeContextCurrent(window);
    glfwSwapInterval(1);
    if (!gladLoadGL(glfwGetProcAddress)) {
        std::fprintf(stderr, "glint: cannot load OpenGL functions\n");
        glfwDestroyWindow(window);
        glfwTerminate();
        return 1;
    }
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    // ImGui's settings in the user's configuration folder, never in the working folder.
    std::string why, ini_path;
    std::string config = ensure_config_dir(&why);
    if (!config.empty()) {
        ini_path = config + "/imgui.ini";
        ImGui::GetIO().IniFilename = ini_path.c_str();
    } else {
        ImGui::GetIO().IniFilename = nullptr;
        std::fprintf(stderr, "glint: warning: no configuration folder (%s); the window layout is not kept\n", why.c_str());
    }
    ImGui::StyleColorsDark();
    glfwSetKeyCallback(window, Viewer::on_key);  // before ImGui's backend installs its own, which chains to it
    ImGui_ImplGlfw_InitForOpenGL(window, true);
    ImGui_ImplOpenGL3_Init("#version 330");

    int status;
    {
        Viewer viewer(options, window);
        if (!viewer.open_scene(options.scene))
            status = 2;
        else
            status = viewer.run();
    }
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    glfwDestroyWindow(window);
    glfwTerminate();
    return status;
}

}  // namespace glint::viewer
