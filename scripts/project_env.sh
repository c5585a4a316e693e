# Sourced by the other scripts (not run): every Python they start from here on runs in this
# checkout's .venv environment, whatever the caller's was (another venv's ROS 2 wheels, their
# bootstrap mark): multigait_control/core/process_env.py says why. A no-op before .venv exists.
if [ -x .venv/bin/python ]; then
  eval "$(.venv/bin/python src/multigait_control/multigait_control/core/process_env.py)"
fi
