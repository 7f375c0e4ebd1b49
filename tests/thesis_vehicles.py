"""The shipped vehicles as the thesis models them: without their powertrain and steering lock
and with the rigid load transfer
(:meth:`handling.vehicle.Vehicle.as_thesis`).

The tests that check the thesis's model at its friction and validity limits (where the shipped
powertrains now limit first) use these; the powertrain's own tests use the shipped vehicles.
"""

from __future__ import annotations

from handling import load_vehicle


def thesis(name):
    """The shipped vehicle ``name`` (or a vehicle) without its powertrain and steering lock."""
    return load_vehicle(name).as_thesis()


#: the reason codes of the powertrain and the steering lock (handling.model.powertrain)
POWERTRAIN_CODES = ("engine_power", "sprocket_speed", "steering_drive", "steer_lock")


def powertrain_demand(vehicle, outputs: dict) -> dict:
    """What a steady state of the thesis's model (its ``outputs``) asks of ``vehicle``'s
    powertrain, written out here from the sides' forces and speeds: the engine power, the
    steering drive's power (skid steerers), the fastest peripheral speed and the largest steered
    wheel angle.

    Notes
    -----
    Sides' powers P = Σ F_x V_p; a skid steerer's main path (F_L + F_R)(V_L + V_R)/2 and steering
    path (F_R − F_L)(V_R − V_L)/2 (Wong, ch. 7); regenerative: P_e = (max(main, 0) +
    |steer|/η_s)/η_t; braked: P_e = (max(P_L, 0) + max(P_R, 0))/η_t, the brake dissipating the
    negative side powers; Ackermann: P_e = max(P_L + P_R, 0)/η_t.
    """
    pt = vehicle.powertrain
    contacts = [key[3:] for key in outputs if key.startswith("Fx_")]
    side = {s: [c for c in contacts if c.endswith(s)] for s in "LR"}
    force = {s: sum(outputs[f"Fx_{c}"] for c in side[s]) for s in "LR"}
    power = {s: sum(outputs[f"Fx_{c}"] * outputs[f"Vp_{c}"] for c in side[s]) for s in "LR"}
    speed = {s: outputs[f"Vp_{side[s][0]}"] for s in "LR"}
    demand = {"peripheral_speed": max(abs(outputs[f"Vp_{c}"]) for c in contacts),
              "wheel_angle": max(abs(outputs[f"delta_{c}"]) for c in contacts)}
    if pt.steering_drive is None:
        demand["engine_power"] = max(power["L"] + power["R"], 0.0) / pt.transmission_efficiency
    elif pt.steering_drive == "regenerative":
        main = 0.5 * (force["L"] + force["R"]) * (speed["L"] + speed["R"])
        steer = abs(0.5 * (force["R"] - force["L"]) * (speed["R"] - speed["L"]))
        demand["engine_power"] = (max(main, 0.0) + steer / pt.steering_efficiency) / pt.transmission_efficiency
        demand["steering_power"] = steer
    else:
        demand["engine_power"] = (max(power["L"], 0.0) + max(power["R"], 0.0)) / pt.transmission_efficiency
        demand["steering_power"] = max(-power["L"], 0.0) + max(-power["R"], 0.0)
    return demand


def violated(vehicle, outputs: dict) -> set:
    """The powertrain and steering-lock codes whose limits a thesis steady state exceeds."""
    demand, pt, codes = powertrain_demand(vehicle, outputs), vehicle.powertrain, set()
    if demand["engine_power"] > pt.max_power:
        codes.add("engine_power")
    if demand["peripheral_speed"] > pt.max_peripheral_speed:
        codes.add("sprocket_speed")
    if pt.max_steering_power is not None and demand["steering_power"] > pt.max_steering_power:
        codes.add("steering_drive")
    lock = vehicle.axles.max_steer_angle
    if lock is not None and demand["wheel_angle"] > lock:
        codes.add("steer_lock")
    return codes
