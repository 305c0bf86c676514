# Voila configuration of `python -m tetherlib app` (loaded through --Voila.config_file_paths, in
# place of any voila.py of the working directory or the user's Jupyter config). The culling and
# the kernel limit are command-line settings (tetherlib.apps.app.voila_command); only a Python
# callable has to be set here.
from tetherlib.apps.app_kernels import set_xsrf_cookie

# Voila's page asks the server to shut its kernel down when it is closed (a beacon on
# beforeunload carrying the _xsrf cookie); the page's response must set that cookie
c.VoilaConfiguration.prelaunch_hook = set_xsrf_cookie  # noqa: F821 -- `c` is given by traitlets
