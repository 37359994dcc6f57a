"""The services of ``opening_node``, written once: names and the QoS both sides use.

- ``deploy`` (std_srvs/srv/Trigger): a drop with the node's current parameters, for stacks
  that set the parameters themselves.
- ``deploy_with_parameters`` (rcl_interfaces/srv/SetParametersAtomically): the given
  parameters and the deploy in one callback. Either every parameter is set and the drop
  starts (``successful`` true, ``reason`` the deploy reply), or nothing changes (``successful``
  false, ``reason`` why). The ``deploy`` executable uses it, so concurrent commands cannot
  leave a refused command's values behind.
- ``abort`` (std_srvs/srv/Trigger): ends an active drop.

Nothing here imports rclpy at import time; :func:`service_qos` imports ``rclpy.qos``.
"""

from typing import Any

DEPLOY = 'deploy'
DEPLOY_WITH_PARAMETERS = 'deploy_with_parameters'
ABORT = 'abort'

#: History of each service's request reader and reply writer (keep last). rclpy's default
#: (the services profile) keeps 10: a burst of more than 10 requests sent before the node
#: takes the first lost the oldest unanswered ones (22 of 32 in a burst from one process).
#: Each request is about 100 bytes, so this history costs at most a few hundred kB.
SERVICE_HISTORY_DEPTH = 4096


def service_qos() -> Any:
    """Reliable, volatile, keep last :data:`SERVICE_HISTORY_DEPTH`: for the node and clients."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=SERVICE_HISTORY_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )
