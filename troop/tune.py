"""`python -m troop.tune planner=NAME`: tune a planner (see `troop.app.tune`).

Ctrl-C is taken over before the slow imports, so an interrupt while starting is one line.
"""

if __name__ == "__main__":
    from troop.app.signals import quiet_until_started

    quiet_until_started()
    from troop.app.tune import entry

    entry()
