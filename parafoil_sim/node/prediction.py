"""The deploy prediction with a wall-time budget, computed in a worker process.

The deploy service must reply with the model's prediction, and rclpy's EventsExecutor does not
run coroutine callbacks, so the callback waits for it: at most :data:`PREDICTION_BUDGET_S`.
The prediction runs in a worker process (spawned, so it shares no thread or lock with the
node's middleware). Within the budget the callback returns its result; past it, the deploy is
refused with a message that names the budget, the worker is killed (so nothing keeps a core
or the interpreter busy) and a fresh one is started; the node goes on answering abort, the
parameter services and SIGTERM at once. Nothing here imports rclpy.
"""

import atexit
import multiprocessing
from multiprocessing.connection import Connection
from typing import Callable, Optional

from parafoil_sim.model.warm_up import warm_up_reefed, warm_up_snatch
from parafoil_sim.node.drop_session import predict, Prediction
from parafoil_sim.node.drop_settings import DropSettings

#: Longest wait of the deploy callback for the prediction, s: with the spin loop's 0.1 s and
#: the node's shutdown (0.3 s measured) this keeps abort, the parameter services and SIGTERM
#: answered within 1 s whatever was deployed. The validation case takes 25 ms.
PREDICTION_BUDGET_S = 0.3
#: Longest wait at start for the worker to import the model and make its first prediction, s.
WORKER_START_S = 60.0


class PredictionRefused(RuntimeError):
    """The prediction exceeded its budget, or no worker was ready to make it."""


def _serve(connection: Connection, function: Callable[[DropSettings], Prediction]) -> None:
    # The worker: one warm-up prediction of the model (imports and caches), the snatch's and
    # the reefed stage's functions (a drop without them never calls them), then one reply per
    # request.
    predict(DropSettings())
    warm_up_snatch()
    warm_up_reefed()
    connection.send(('ready', None))
    while True:
        try:
            settings = connection.recv()
        except EOFError:  # the node has gone
            return
        try:
            connection.send(('ok', function(settings)))
        except Exception as error:  # handed to the node, which refuses the deploy with it
            connection.send(('error', error))


class BudgetedPredictor:
    """Call :func:`predict` in a worker process and wait for it at most ``budget_s``.

    Parameters
    ----------
    budget_s
        Longest wait for one prediction, s.
    function
        The prediction, a module-level function (``predict``; tests pass a slow one).
    """

    def __init__(
        self,
        budget_s: float = PREDICTION_BUDGET_S,
        function: Callable[[DropSettings], Prediction] = predict,
    ) -> None:
        self.budget_s = budget_s
        self._function = function
        self._context = multiprocessing.get_context('spawn')
        self._process: Optional[multiprocessing.process.BaseProcess] = None
        self._connection: Optional[Connection] = None
        self._ready = False
        self._start()
        atexit.register(self.close)

    def _start(self) -> None:
        ours, theirs = self._context.Pipe()
        self._process = self._context.Process(
            target=_serve, args=(theirs, self._function), name='deploy-prediction', daemon=True
        )
        self._process.start()
        theirs.close()
        self._connection, self._ready = ours, False

    def _restart(self) -> None:
        self.close()
        self._start()

    def close(self) -> None:
        """Kill the worker (at once: it may be in the middle of a long prediction)."""
        if self._process is not None and self._process.is_alive():
            self._process.kill()
            self._process.join(5.0)
        if self._connection is not None:
            self._connection.close()
        self._process = self._connection = None

    def warm_up(self, timeout_s: float = WORKER_START_S) -> None:
        """Wait until the worker has imported the model and made its first prediction."""
        self._wait_ready(timeout_s)
        if not self._ready:
            raise RuntimeError(f'the prediction worker did not start within {timeout_s:g} s')

    def _wait_ready(self, timeout_s: float) -> None:
        if not self._ready and self._connection.poll(timeout_s):
            self._ready = self._connection.recv()[0] == 'ready'

    def __call__(self, settings: DropSettings) -> Prediction:
        """Return the prediction of ``settings``.

        Raises
        ------
        PredictionRefused
            If it takes longer than the budget (the worker is then replaced), or the worker
            replacing one is not ready yet.
        Exception
            Whatever the prediction raised (a failed solve).
        """
        if self._process is None or not self._process.is_alive():
            self._restart()
        self._wait_ready(self.budget_s)
        if not self._ready:
            raise PredictionRefused(
                f'the prediction worker is still starting (budget {self.budget_s:g} s); deploy'
                ' again in a few seconds'
            )
        self._connection.send(settings)
        if not self._connection.poll(self.budget_s):
            self._restart()
            raise PredictionRefused(
                f'the prediction took longer than its budget of {self.budget_s:g} s'
            )
        status, value = self._connection.recv()
        if status == 'error':
            raise value
        return value
