"""The deploy prediction with a wall-time budget, computed off the executor's thread.

The deploy service must reply with the model's prediction, and rclpy's EventsExecutor does not
run coroutine callbacks, so the callback waits for it: at most :data:`PREDICTION_BUDGET_S`.
The prediction itself runs in a daemon thread. Within the budget the callback returns its
result; past it, the deploy is refused with a message that names the budget, the node goes on
answering abort, the parameter services and SIGTERM at once, and the thread finishes on its own
(the input bounds keep every prediction finite: some 0.3 s at most on an idle machine, a long
glide from 20 km) while further deploys are refused until it has. Nothing here imports rclpy.
"""

import threading
from typing import Callable, Optional

from parafoil_sim.node.drop_session import DropSettings, predict, Prediction

#: Longest wait of the deploy callback for the prediction, s: with the spin loop's 0.1 s this
#: keeps abort, the parameter services and SIGTERM answered within 1 s whatever was deployed.
PREDICTION_BUDGET_S = 0.5


class PredictionRefused(RuntimeError):
    """The prediction exceeded its budget, or an earlier one that did still runs."""


class BudgetedPredictor:
    """Call :func:`predict` in a worker thread and wait for it at most ``budget_s``.

    Parameters
    ----------
    budget_s
        Longest wait for one prediction, s.
    function
        The prediction (``predict``; tests pass a slow one).
    """

    def __init__(
        self,
        budget_s: float = PREDICTION_BUDGET_S,
        function: Callable[[DropSettings], Prediction] = predict,
    ) -> None:
        self.budget_s = budget_s
        self._function = function
        self._late: Optional[threading.Thread] = None

    def warm_up(self) -> None:
        """Predict the default drop once, in this thread: the first call imports and caches."""
        self._function(DropSettings())

    def __call__(self, settings: DropSettings) -> Prediction:
        """Return the prediction of ``settings``.

        Raises
        ------
        PredictionRefused
            If it takes longer than the budget, or the last one that did has not finished.
        Exception
            Whatever the prediction raised (a failed solve).
        """
        if self._late is not None and self._late.is_alive():
            raise PredictionRefused(
                f'the previous prediction exceeded its budget of {self.budget_s:g} s and still'
                ' runs; deploy again when it has finished'
            )
        outcome: dict = {}
        done = threading.Event()

        def work() -> None:
            try:
                outcome['prediction'] = self._function(settings)
            except Exception as error:  # handed to the caller
                outcome['error'] = error
            finally:
                done.set()

        thread = threading.Thread(target=work, name='deploy-prediction', daemon=True)
        thread.start()
        if not done.wait(self.budget_s):
            self._late = thread
            raise PredictionRefused(
                f'the prediction took longer than its budget of {self.budget_s:g} s'
            )
        if 'error' in outcome:
            raise outcome['error']
        return outcome['prediction']
