"""`python -m troop.run`: the command (see `troop.app.cli`).

Ctrl-C is taken over before the slow imports, so an interrupt while starting is one line.
"""

if __name__ == "__main__":
    from troop.app.signals import quiet_until_started

    quiet_until_started()
    from troop.app.cli import entry

    entry()
