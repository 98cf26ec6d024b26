"""The viewer's page: avatar picker, timestep and play, segments, regions overlay, transfer panel.

:class:`ViewerApp` wires viser GUI panels to the catalog (:mod:`.catalog`), the drawn avatar
(:mod:`.splat_view`) and the swap pipeline's own code (:mod:`.transfer`).
"""

from __future__ import annotations

import html
import logging
import threading
import time
import traceback
from typing import Any

import numpy as np
import viser

from faceparts_pipeline.formats.gaussian_ply import write_gaussian_ply
from faceparts_pipeline.globalize import standard_3dgs
from faceparts_pipeline.regions.find import REGIONS
from faceparts_pipeline.viewer.catalog import FIRST_RUN, AvatarData, ProjectCatalog, ViewerError
from faceparts_pipeline.viewer.scene import DISPLAY_SIZE, Group, display_frame, region_colours, segment_groups, whole_group
from faceparts_pipeline.viewer.splat_view import MODES, NO_ISOLATE, Shown, SplatView
from faceparts_pipeline.viewer.transfer import Preview, TransferChoice, preview, save

log = logging.getLogger(__name__)
PREVIEW = "preview:"
PLAY_FPS = 8.0
WHOLE_AVATAR = "(whole avatar)"  # the Download choice that is not one segment
CAMERA_DISTANCE = 3.0  # head heights from the head's centre
CAMERA_FOV_DEG = 35.0


def _hex(colour: tuple[float, float, float]) -> str:
    return "#" + "".join(f"{int(round(255 * c)):02x}" for c in colour)


class ViewerApp:
    """One viewer on one project: state shared by every browser tab connected to the server."""

    def __init__(self, server: viser.ViserServer, catalog: ProjectCatalog, avatar: str | None = None) -> None:
        self.server, self.catalog = server, catalog
        self.view = SplatView(server)
        self._avatars: dict[str, AvatarData] = {}
        self._lock = threading.RLock()
        self._playing = threading.Event()
        self._camera_set = False
        self.preview: Preview | None = None
        self.saving: threading.Thread | None = None
        server.gui.configure_theme(control_width="large")
        self._build_panels()
        known = catalog.known_avatars()
        if avatar is not None:
            catalog.check_avatar(avatar)
        if not known:
            self.status(
                f"**No avatars in this project yet.** Run `{FIRST_RUN}` (demo avatars, segments and a transfer) or "
                "`kedro run --pipelines=synthesize`, then reload this page. Your own avatars go under "
                "`data/01_raw/avatars/<id>/` (see the README)."
            )
            return
        self.select_avatar(avatar or known[0])

    # --- panels ---------------------------------------------------------------------------------
    def _build_panels(self) -> None:
        gui = self.server.gui
        self.status_md = gui.add_markdown(f"Project: `{self.catalog.project_path}`")
        with gui.add_folder("Avatar"):
            known = self.catalog.known_avatars() or ["(none)"]
            self.avatar_dd = gui.add_dropdown("Avatar", known, hint="configured avatars, then saved swaps")
            self.timestep = gui.add_slider("Timestep", min=0, max=1, step=1, initial_value=0)
            self.play = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY)
            self.regions_cb = gui.add_checkbox("Regions overlay", False, hint="colour every Gaussian by its face region")
            self.reload_btn = gui.add_button("Reload catalog", hint="find new segments and swaps")
        self.segments_folder = gui.add_folder("Segments")
        self._segment_controls: list[Any] = []
        with gui.add_folder("Transfer"):
            self.source_dd = gui.add_dropdown("Source", ["(none)"])
            self.source_segments = gui.add_folder("Source segments")
            self._source_boxes: dict[str, viser.GuiCheckboxHandle] = {}
            self.target_dd = gui.add_dropdown("Target", ["(none)"])
            self.strategy_dd = gui.add_dropdown("Strategy", ["replacement", "overlap"])
            self.n_num = gui.add_number("n", 2, min=0, step=1, hint="replacement: drop a triangle's own when more land")
            self.o_slider = gui.add_slider("o", min=0.0, max=1.0, step=0.05, initial_value=0.3, hint="overlap: opacity x o")
            self.hair_cb = gui.add_checkbox("Hair transplant", False)
            self.live_cb = gui.add_checkbox("Live preview", False, hint="show the merged avatar, updated on every change")
            self.save_btn = gui.add_button("Save transfer", hint="run the swap pipeline with these parameters")
            self.transfer_md = gui.add_markdown("")
        self.avatar_dd.on_update(lambda _: self._guarded(lambda: self.select_avatar(self.avatar_dd.value)))
        self.timestep.on_update(lambda _: self._guarded(lambda: self.view.set_timestep(int(self.timestep.value))))
        self.play.on_click(lambda _: self.toggle_play())
        self.regions_cb.on_update(lambda _: self._guarded(self._apply_overlay))
        self.reload_btn.on_click(lambda _: self._guarded(self.reload))
        self.source_dd.on_update(lambda _: self._guarded(self._source_changed))
        for handle in (self.target_dd, self.strategy_dd, self.n_num, self.o_slider, self.hair_cb, self.live_cb):
            handle.on_update(lambda _: self._guarded(self._transfer_changed))
        self.save_btn.on_click(lambda _: self._guarded(self.save_transfer))
        self._fill_transfer_choices()

    def status(self, text: str) -> None:
        self.status_md.content = text

    def _guarded(self, action) -> None:
        """Run a GUI action; a failure is shown on the page (and logged) instead of lost in a thread."""
        try:
            with self._lock:
                action()
        except Exception as exc:  # noqa: BLE001  (shown to the user, who can fix the input)
            log.warning("viewer: %s", exc)
            log.debug("%s", traceback.format_exc())
            self.status(f"**Error:** {html.escape(str(exc))}")

    # --- avatars --------------------------------------------------------------------------------
    def avatar(self, avatar_id: str) -> AvatarData:
        """An avatar from the catalog, loaded once per session (``Reload catalog`` forgets them)."""
        if avatar_id not in self._avatars:
            self._avatars[avatar_id] = self.catalog.load_avatar(avatar_id)
        return self._avatars[avatar_id]

    def reload(self) -> None:
        self.catalog.reload()
        self._avatars.clear()
        self.view.forget("")
        known = self.catalog.known_avatars() or ["(none)"]
        self.avatar_dd.options = known
        self._fill_transfer_choices()
        if self.avatar_dd.value in known and known != ["(none)"]:
            self.select_avatar(self.avatar_dd.value)
        self.status(f"Catalog reloaded: {len(known)} avatars.")

    def select_avatar(self, avatar_id: str) -> None:
        """Show an avatar from the picker (live preview off)."""
        if avatar_id == "(none)":
            return
        data = self.avatar(avatar_id)
        if self.avatar_dd.value != avatar_id:
            self.avatar_dd.value = avatar_id  # calls back into here once, with the value set
            return
        self.live_cb.value = False
        groups = segment_groups(data.segments, data.clusters, len(data.table)) if data.segments is not None else None
        self._show(avatar_id, data, groups or whole_group(len(data.table)))
        if data.segments is None:
            self.status(f"Showing `{avatar_id}` ({len(data.table):,} Gaussians). {data.missing_segments_hint()}.")
        else:
            self.status(f"Showing `{avatar_id}`: {len(data.table):,} Gaussians, {len(data.segments)} segments.")

    def _show(self, key: str, data: AvatarData, groups: list[Group], table=None, rig=None) -> None:
        table = data.table if table is None else table
        rig = data.rig if rig is None else rig
        frame = display_frame(rig, table)
        shown = Shown(key, table, rig, frame, groups, {g.key: "shown" for g in groups})
        shown.overlay = self._overlay(data, shown) if self.regions_cb.value else None
        self._place_camera(frame)
        steps = shown.num_timesteps
        self.timestep.max = max(steps - 1, 1)
        self.timestep.disabled = steps == 1
        self.view.show(shown, min(int(self.timestep.value), steps - 1))
        self._build_segment_panel(shown, data)

    def _place_camera(self, frame) -> None:
        if self._camera_set:
            return
        self.server.scene.set_up_direction(tuple(float(v) for v in frame.up))
        position = CAMERA_DISTANCE * DISPLAY_SIZE * (np.asarray(frame.front) + 0.15 * np.asarray(frame.up))
        camera = self.server.initial_camera
        camera.fov = np.deg2rad(CAMERA_FOV_DEG)
        camera.look_at = (0.0, 0.0, 0.0)
        camera.up = tuple(float(v) for v in frame.up)
        camera.position = tuple(float(v) for v in position)
        self._camera_set = True

    def _overlay(self, data: AvatarData, shown: Shown) -> np.ndarray | None:
        if data.gaussian_regions is None or shown.key.startswith(PREVIEW):
            return None
        return region_colours(data.gaussian_regions, len(shown.table), list(REGIONS))

    def _apply_overlay(self) -> None:
        shown = self.view.shown
        if shown is None:
            return
        data = self._avatars.get(shown.key)
        shown.overlay = self._overlay(data, shown) if (self.regions_cb.value and data is not None) else None
        if self.regions_cb.value and shown.overlay is None:
            self.status(
                f"No landmark regions for `{shown.key}` yet: run `kedro run --pipelines=segment` "
                "(regions are found first), then Reload catalog."
            )
        self.view.draw()

    def toggle_play(self) -> None:
        """Play / pause the rig's motion (the slider follows)."""
        if self._playing.is_set():
            self._playing.clear()
            self.play.label, self.play.icon = "Play", viser.Icon.PLAYER_PLAY
            return
        self._playing.set()
        self.play.label, self.play.icon = "Pause", viser.Icon.PLAYER_PAUSE
        threading.Thread(target=self._play_loop, name="viewer-play", daemon=True).start()

    def _play_loop(self) -> None:
        while self._playing.is_set():
            start = time.perf_counter()
            shown = self.view.shown
            if shown is not None and shown.num_timesteps > 1:
                self._guarded(lambda: setattr(self.timestep, "value", (int(self.timestep.value) + 1) % shown.num_timesteps))
            time.sleep(max(0.0, 1.0 / PLAY_FPS - (time.perf_counter() - start)))

    # --- segments -------------------------------------------------------------------------------
    def _build_segment_panel(self, shown: Shown, data: AvatarData) -> None:
        for handle in self._segment_controls:
            handle.remove()
        self._segment_controls = []
        gui = self.server.gui
        with self.segments_folder:
            if data.segments is None and not shown.key.startswith(PREVIEW):
                self._segment_controls.append(gui.add_markdown(data.missing_segments_hint() + "."))
                return
            rows = "\n".join(
                f"| <span style='color:{_hex(g.colour)}'>&#9632;</span> | {html.escape(g.name)} | `{g.key}` | {g.count:,} |"
                for g in shown.groups
            )
            self._segment_controls.append(gui.add_markdown(f"| | name | id | Gaussians |\n|---|---|---|---|\n{rows}"))
            isolate = gui.add_dropdown("Isolate", [NO_ISOLATE, *(g.key for g in shown.groups)], hint="show only this one")
            isolate.on_update(lambda _: self._guarded(lambda: self._set_isolated(isolate.value)))
            self._segment_controls.append(isolate)
            part = gui.add_dropdown("Download", [WHOLE_AVATAR, *(g.key for g in shown.groups)], hint="a part for splat tools")
            button = gui.add_button(
                "Download .ply", icon=viser.Icon.DOWNLOAD, hint="standard 3DGS PLY at this timestep (SuperSplat, splat-transform)"
            )
            button.on_click(lambda event: self._guarded(lambda: self.download(event.client, part.value)))
            self._segment_controls += [part, button]
            for group in shown.groups:
                control = gui.add_dropdown(
                    f"{group.name} {group.key}", MODES, hint=f"{group.count:,} Gaussians: shown, hidden or tinted"
                )
                control.on_update(lambda event, key=group.key: self._guarded(lambda: self._set_mode(key, event.target.value)))
                self._segment_controls.append(control)

    def download(self, client: viser.ClientHandle, key: str) -> str:
        """Send the shown avatar, or one of its segments, to ``client`` as a standard 3DGS PLY; its file name."""
        shown = self.view.shown
        if shown is None:
            raise ViewerError("no avatar shown: pick one first")
        group = next((g for g in shown.groups if g.key == key), None)
        if group is None and key != WHOLE_AVATAR:
            raise ViewerError(f"no segment {key!r} in {shown.key}: pick one of {[g.key for g in shown.groups]}")
        timestep = min(int(self.timestep.value), shown.num_timesteps - 1)
        rows = None if group is None else group.index
        data = write_gaussian_ply(standard_3dgs(shown.table, shown.rig, timestep, rows))
        name = f"{shown.key}.ply" if group is None else f"{shown.key}_{group.name}_{group.key}.ply"
        client.send_file_download(name, data)
        self.status(
            f"Sent `{name}` ({len(data) / 1e6:.1f} MB, timestep {timestep}). For SuperSplat: "
            f"`js/node_modules/.bin/splat-transform -g cpu {name} {name[:-4]}.sog` (docs/export.md)."
        )
        return name

    def _set_mode(self, key: str, mode: str) -> None:
        shown = self.view.shown
        if shown is not None and key in shown.modes:
            shown.modes[key] = mode
            self.view.draw()

    def _set_isolated(self, key: str) -> None:
        shown = self.view.shown
        if shown is not None:
            shown.isolated = key
            self.view.draw()

    # --- transfer -------------------------------------------------------------------------------
    def _segmented(self) -> list[str]:
        return [a for a in self.catalog.avatars_on_disk() if self.catalog.catalog.exists(f"{a}.segments")]

    def _fill_transfer_choices(self) -> None:
        sources = self._segmented()
        targets = self.catalog.avatars_on_disk()
        if not sources:
            self.transfer_md.content = (
                f"No avatar has segments yet: run `{FIRST_RUN}` or `kedro run --pipelines=segment`, then Reload catalog."
            )
            return
        self.source_dd.options = sources
        self.target_dd.options = targets
        if self.target_dd.value == self.source_dd.value and len(targets) > 1:
            self.target_dd.value = next(t for t in targets if t != self.source_dd.value)
        self._source_changed()

    def _source_changed(self) -> None:
        source = self.source_dd.value
        if source == "(none)":
            return
        data = self.avatar(source)
        for box in self._source_boxes.values():
            box.remove()
        self._source_boxes = {}
        with self.source_segments:  # by semantic name, as the swap pipeline takes them: every segment of that name
            counts = data.segments.groupby("name", sort=False)["count"].agg(["sum", "size"])
            for name, row in counts.iterrows():
                hint = f"{int(row['sum']):,} Gaussians in {int(row['size'])} segment(s)"
                box = self.server.gui.add_checkbox(str(name), False, hint=hint)
                box.on_update(lambda _: self._guarded(self._transfer_changed))
                self._source_boxes[str(name)] = box
        self._transfer_changed()

    def choice(self) -> TransferChoice:
        """The transfer the panel describes (segments by name, as ticked)."""
        segments = tuple(key for key, box in self._source_boxes.items() if box.value)
        return TransferChoice(
            source=self.source_dd.value,
            target=self.target_dd.value,
            segments=segments,
            strategy=self.strategy_dd.value,
            n=int(self.n_num.value),
            o=float(self.o_slider.value),
            hair_transplant=bool(self.hair_cb.value),
        )

    def _transfer_changed(self) -> None:
        choice = self.choice()
        if not choice.segments:
            self.transfer_md.content = "Tick the source segments to move."
            if not self.live_cb.value and self.view.shown is not None and self.view.shown.key.startswith(PREVIEW):
                self.select_avatar(self.avatar_dd.value)
            return
        if choice.source == choice.target:
            self.transfer_md.content = "Pick a target other than the source."
            return
        lines = [
            "The same transfer from the command line:",
            f"```bash\n{choice.kedro_command()}\n```",
            f"```bash\n{choice.project_command()}\n```",
        ]
        if self.live_cb.value:
            self.show_preview(choice)
            s = self.preview.summary
            lines.insert(
                0, f"Preview `{choice.name}`: {s['transferred']:,} Gaussians in, {s['removed']:,} removed, {s['dimmed']:,} dimmed"
            )
        elif self.view.shown is not None and self.view.shown.key.startswith(PREVIEW):
            self.select_avatar(self.avatar_dd.value)
        self.transfer_md.content = "\n\n".join(lines)

    def show_preview(self, choice: TransferChoice) -> None:
        """Merge with the swap pipeline's code and show the edited avatar: target part and transferred part."""
        source, target = self.avatar(choice.source), self.avatar(choice.target)
        self.preview = preview(choice, source, target)
        transferred = np.asarray(self.preview.transferred)
        kept = np.setdiff1d(np.arange(len(self.preview.table)), transferred)
        groups = [
            Group("target", f"{choice.target} (kept)", kept, (0.6, 0.6, 0.6)),
            Group("transferred", f"from {choice.source}", transferred, (0.95, 0.35, 0.1)),
        ]
        key = f"{PREVIEW}{choice.name}:{choice.strategy}:{choice.n}:{choice.o}:{choice.hair_transplant}"
        self._show(key, target, groups, table=self.preview.table, rig=self.preview.rig)
        self.status(f"Live preview of `{choice.name}` on `{choice.target}` (nothing saved yet).")

    def save_transfer(self) -> None:
        """Run the swap pipeline for the panel's transfer in the background; the result joins the picker."""
        choice = self.choice()
        if not choice.segments or choice.source == choice.target:
            raise ViewerError("pick a source, its segments and another target before saving")
        if self.saving is not None and self.saving.is_alive():
            raise ViewerError("a transfer is being saved; wait for it to finish")

        def work() -> None:
            try:
                save(choice, self.catalog.project_path, self.catalog.env)
            except Exception as exc:  # noqa: BLE001
                log.exception("viewer: saving %s failed", choice.name)
                self.status(f"**Saving `{choice.name}` failed:** {html.escape(str(exc))}")
                return
            with self._lock:
                self.avatar_dd.options = self.catalog.known_avatars()
            self.status(
                f"Saved `{choice.name}` with the swap pipeline (data/07_model_output/swaps/{choice.name}/, pictures in "
                f"data/08_reporting/swaps/{choice.name}/): pick `swap_{choice.name}` in the avatar list."
            )

        self.status(f"Saving `{choice.name}`: running `{choice.kedro_command()}` ...")
        saving = threading.Thread(target=work, name="viewer-save", daemon=True)
        saving.start()
        self.saving = saving  # only once started: whoever sees it may join it
