"""One browser's control panel: its sections (one module each under sections/) in folders,
and its chart panel. Callbacks only enqueue engine commands; sync() brings every control back
in line with the engine, so a change made in one browser or over HTTP shows in all of them."""

from __future__ import annotations

from concurrent.futures import Executor

import viser

from grasplab.app.batch.learning_jobs import LearningJobs
from grasplab.app.live.engine import Engine, Snapshot
from grasplab.app.viewer.charts import ChartPanel
from grasplab.app.viewer.contacts import ContactView
from grasplab.app.viewer.context import PanelContext
from grasplab.app.viewer.ghost import GhostView
from grasplab.app.viewer.scrub import Scrub
from grasplab.app.viewer.sections.compare import CompareSection
from grasplab.app.viewer.sections.contacts import ContactsSection
from grasplab.app.viewer.sections.controller import ControllerSection
from grasplab.app.viewer.sections.drag import DragSection
from grasplab.app.viewer.sections.grasp import GraspSection
from grasplab.app.viewer.sections.learning import LearningSection
from grasplab.app.viewer.sections.perturb import PerturbSection
from grasplab.app.viewer.sections.record import RecordSection
from grasplab.app.viewer.sections.run import RunSection
from grasplab.app.viewer.sections.slip import SlipSection
from grasplab.app.viewer.sections.status import StatusSection
from grasplab.app.viewer.sections.tactile import TactileSection
from grasplab.app.viewer.tactile import TactileView


class Panel:
    """The GUI of one connected client.

    Args:
        client: the viser client.
        engine: the live engine.
        token: if set, controls stay disabled until this client enters it.
        learning: the learning jobs the panel follows.
        export: where the Record folder's MCAP download is made (a worker lane).
        contact_view: how the 3D view draws the contacts (shared by every browser).
        scrub: how far back the 3D view and the charts look (shared by every browser).
        tactile_view: how the 3D view and the charts draw the taxels (the same).
        ghost: the A/B ghost in the 3D view (the same).
    """

    def __init__(
        self,
        client: viser.ClientHandle,
        engine: Engine,
        token: str | None,
        learning: LearningJobs | None = None,
        export: Executor | None = None,
        contact_view: ContactView | None = None,
        scrub: Scrub | None = None,
        tactile_view: TactileView | None = None,
        ghost: GhostView | None = None,
    ) -> None:
        self.client = client
        self.ctx = ctx = PanelContext(client, engine, token)
        self._version = -1
        snap = engine.snapshot()
        st = snap.settings
        gui = client.gui
        with gui.add_folder("Status"):
            self.status = StatusSection(ctx, snap)
        with gui.add_folder("Run"):
            self.run = RunSection(ctx, snap, scrub or Scrub())
        with gui.add_folder("Grasp"):
            self.grasp = GraspSection(ctx, st)
        with gui.add_folder("Controller"):
            self.controller = ControllerSection(ctx, st)
        with gui.add_folder("Slip prevention", expand_by_default=False):
            self.slip = SlipSection(ctx, st)
        with gui.add_folder("References and learning (seed 000)", expand_by_default=False):
            self.learning = LearningSection(ctx, st, learning)
        with gui.add_folder("Perturbations"):
            self.perturb = PerturbSection(ctx)
        with gui.add_folder("Drag"):
            self.drag = DragSection(ctx)
        with gui.add_folder("Record"):
            self.record = RecordSection(ctx, export)
        with gui.add_folder("Contacts"):
            self.contacts = ContactsSection(gui, contact_view or ContactView())
        tactile_view = tactile_view or TactileView()
        with gui.add_folder("Tactile pads"):
            self.tactile = TactileSection(gui, tactile_view)
        self.plots = ChartPanel(client, snap, tactile_view)
        self.compare: CompareSection | None = None
        if ghost is not None:  # after the chart panel: its charts are a tab there
            with gui.add_folder("Compare"):
                self.compare = CompareSection(gui, self.plots, ghost)
        ctx.set_enabled(ctx.authorized)
        self.sync(snap)

    def sync(self, snap: Snapshot) -> None:
        """Show the engine's state in this client's controls."""
        self.status.sync(snap)
        self.controller.sync(snap)
        self.plots.sync(snap)
        self.run.sync(snap)
        self.record.sync(snap)
        self.drag.sync(snap)
        self.contacts.sync()
        self.tactile.sync()
        if self.compare is not None:
            self.compare.sync()
        self.plots.show_learning(self.learning.sync())
        st = snap.settings
        if st.version == self._version:
            return
        self._version = st.version
        self.controller.sync_settings(st)
        self.slip.sync_settings(st)
        self.grasp.sync_settings(st)
        self.learning.sync_settings(st)
