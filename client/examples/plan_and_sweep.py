#!/usr/bin/python3
"""Call the Apsis service from Python: one PlanTransfer, one SweepThrustLevels stream, and a
rejected request whose google.rpc.BadRequest field violations are printed.

Needs Debian's python3-grpcio and python3-protobuf, and the stubs that the build generates
(protoc + grpc_python_plugin) into <build>/client/python:

    PYTHONPATH=build/client/python /usr/bin/python3 client/examples/plan_and_sweep.py \
        --server 127.0.0.1:50051
"""

import argparse
import json
import sys

import grpc

from apsis.v1 import transfer_planner_pb2 as apsis_pb2
from apsis.v1 import transfer_planner_pb2_grpc as apsis_grpc
from google.rpc import error_details_pb2, status_pb2

# Spread calls over every address the target resolves to, as the C++ client does.
ROUND_ROBIN = json.dumps({"loadBalancingConfig": [{"round_robin": {}}]})


def field_violations(error):
    """The BadRequest field violations in a failed call's grpc-status-details-bin trailer."""
    for key, value in error.trailing_metadata() or ():
        if key != "grpc-status-details-bin":
            continue
        status = status_pb2.Status.FromString(value)
        for detail in status.details:
            bad_request = error_details_pb2.BadRequest()
            if detail.Unpack(bad_request):
                yield from bad_request.field_violations


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--server", default="127.0.0.1:50051", help="HOST:PORT of apsis-server")
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds per call")
    parser.add_argument("--thrust-levels", default="100000,1000,10",
                        help="comma-separated T/m0 levels in N/kg for the sweep")
    args = parser.parse_args()
    levels = [float(x) for x in args.thrust_levels.split(",") if x]

    with grpc.insecure_channel(args.server, options=[("grpc.service_config", ROUND_ROBIN)]) as channel:
        stub = apsis_grpc.TransferPlannerServiceStub(channel)

        # One transfer: the paper's LEO -> GEO (orbits left out = the paper's) at T/m0 = 10 N/kg.
        plan = stub.PlanTransfer(
            apsis_pb2.PlanTransferRequest(thrust_to_mass_n_per_kg=10.0), timeout=args.timeout)
        dv = plan.effective_delta_v
        print(f"plan: {len(plan.arcs)} arcs, total delta-v {dv.total_mps:.1f} m/s "
              f"(impulsive {plan.impulsive_delta_v.total_mps:.1f}), "
              f"{plan.transfer_time_s / 3600:.2f} h, served by {plan.served_by}")

        # A sweep: one response per level, streamed as each finishes.
        print(f"{'T/m0 (N/kg)':>12} {'first burn':>11} {'plane change':>13} "
              f"{'recirc.':>9} {'total':>9}")
        request = apsis_pb2.SweepThrustLevelsRequest(thrust_to_mass_n_per_kg=levels)
        for level in stub.SweepThrustLevels(request, timeout=args.timeout):
            dv = level.plan.effective_delta_v
            print(f"{level.thrust_to_mass_n_per_kg:>12g} {dv.first_burn_mps:>11.1f} "
                  f"{dv.plane_change_mps:>13.1f} {dv.recircularization_mps:>9.1f} "
                  f"{dv.total_mps:>9.1f}")

        # A bad input: INVALID_ARGUMENT with the offending field named.
        try:
            stub.PlanTransfer(apsis_pb2.PlanTransferRequest(thrust_to_mass_n_per_kg=-1.0),
                              timeout=args.timeout)
        except grpc.RpcError as error:
            print(f"rejected: {error.code().name}: {error.details()}")
            for violation in field_violations(error):
                print(f"  {violation.field}: {violation.description}")
            if error.code() != grpc.StatusCode.INVALID_ARGUMENT:
                return 1
        else:
            print("a negative thrust-to-mass was accepted", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except grpc.RpcError as error:
        print(f"apsis example: {error.code().name}: {error.details()}", file=sys.stderr)
        sys.exit(1)
