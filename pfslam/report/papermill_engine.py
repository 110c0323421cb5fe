"""A papermill engine that cannot deadlock on ipywidgets explorers (used by :mod:`pfslam.report.driver`).

papermill executes a notebook through nbclient, which plays the front end of every ``Output`` widget:
when a cell displays into one (``ipywidgets.interact`` does, for each explorer), nbclient keeps the
output in the widget state that the static HTML renders, and also *sends* the new state back to the
kernel on the shell socket. That send happens inside the coroutine reading IOPub, while another
coroutine is awaiting the cell's ``execute_reply`` on the same shell socket. ZeroMQ signals readable
sockets through an edge-triggered descriptor, and the send can consume the edge that announced the
reply: the reply then sits in the socket, the client waits for it, the kernel sits idle, until the cell
timeout. nbclient issue #312 (open) describes it; here it hung chapter 8 on the whole Intel log, at the
relation explorer, every time (the kernel had run the cell: its 10 widgets existed).

The engine below keeps everything else of papermill's default engine and only drops that echo: in a
batch execution no kernel code reads ``Output.outputs`` back, and nbclient still records the outputs in
the saved widget state (which is what the book shows).
"""

from __future__ import annotations

from typing import Any

from nbclient.output_widget import OutputWidget
from papermill.clientwrap import PapermillNotebookClient
from papermill.engines import NBClientEngine, papermill_engines
from papermill.log import logger
from papermill.utils import merge_kwargs, remove_args

ENGINE_NAME = "pfslam"
"""The name to pass as ``papermill.execute_notebook(..., engine_name=ENGINE_NAME)``."""


class RecordingOutputWidget(OutputWidget):
    """nbclient's Output widget front end, without sending its state back over the shell socket."""

    def sync_state(self) -> None:
        """Do nothing: the outputs stay in nbclient's widget state, the kernel is not told."""


class RecordingNotebookClient(PapermillNotebookClient):
    """papermill's client with :class:`RecordingOutputWidget` as the Output widget front end."""

    def __init__(self, nb_man: Any, km: Any = None, raise_on_iopub_timeout: bool = True, **kw: Any) -> None:
        super().__init__(nb_man, km=km, raise_on_iopub_timeout=raise_on_iopub_timeout, **kw)
        self.widget_registry["@jupyter-widgets/output"]["OutputModel"] = RecordingOutputWidget


class RecordingEngine(NBClientEngine):
    """papermill's ``nbclient`` engine, executing with :class:`RecordingNotebookClient`."""

    @classmethod
    def execute_managed_notebook(
        cls,
        nb_man: Any,
        kernel_name: str,
        log_output: bool = False,
        stdout_file: Any = None,
        stderr_file: Any = None,
        start_timeout: float = 60,
        execution_timeout: float | None = None,
        **kwargs: Any,
    ) -> Any:
        """As :meth:`papermill.engines.NBClientEngine.execute_managed_notebook`, with the client above."""
        kwargs = remove_args(["input_path"], **kwargs)
        safe_kwargs = remove_args(["timeout", "startup_timeout"], **kwargs)
        final_kwargs = merge_kwargs(
            safe_kwargs,
            timeout=execution_timeout if execution_timeout else kwargs.get("timeout"),
            startup_timeout=start_timeout,
            kernel_name=kernel_name,
            log=logger,
            log_output=log_output,
            stdout_file=stdout_file,
            stderr_file=stderr_file,
        )
        return RecordingNotebookClient(nb_man, **final_kwargs).execute()


papermill_engines.register(ENGINE_NAME, RecordingEngine)
