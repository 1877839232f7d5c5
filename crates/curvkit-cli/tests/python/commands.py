"""The command line of the check scripts: `script.py CMD ARGS... + CMD ARGS...`, each command
run in turn with its arguments, so one Python start serves several checks."""
import sys


def run(commands, argv=None):
    """Runs the `+`-separated commands of `argv` (default: the script's arguments)."""
    command = []
    for word in (sys.argv[1:] if argv is None else argv) + ["+"]:
        if word != "+":
            command.append(word)
            continue
        if command:
            if command[0] not in commands:
                sys.exit(f"unknown command {command[0]}")
            commands[command[0]](*command[1:])
        command = []
