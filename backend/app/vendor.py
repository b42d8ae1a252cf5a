"""Third-party browser code the dashboard loads, served from installed Python packages (no CDN, no copy in git)."""

from pathlib import Path

import plotly
from fastapi import APIRouter
from fastapi.responses import FileResponse

# Plotly.js (MIT licence, see the header of the file) as shipped inside the plotly Python package.
PLOTLY_JS = Path(plotly.__file__).parent / "package_data" / "plotly.min.js"

router = APIRouter(prefix="/vendor", include_in_schema=False)


@router.get("/plotly.min.js")
def read_plotly_js() -> FileResponse:
    """The plotly.min.js of the installed plotly package (ETag and Last-Modified let browsers revalidate)."""
    return FileResponse(PLOTLY_JS, media_type="text/javascript", headers={"Cache-Control": "public, max-age=3600"})
