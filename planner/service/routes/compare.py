"""The weight profiles of one job compared (the CLI's ``compare-weights``)."""

from __future__ import annotations

from fastapi import APIRouter, Depends, Request
from fastapi.responses import JSONResponse

from .. import work
from ..models import CompareRequest, error_responses
from ..runner import JobRunner
from .common import API, checked_job, get_runner

router = APIRouter()


@router.post(f"{API}/compare-weights", responses=error_responses(400, 413, 422, 503, 504))
async def compare(req: CompareRequest, request: Request, runner: JobRunner = Depends(get_runner)):
    checked_job(request, req.job)
    return JSONResponse(await runner.run(work.compare_job, req.job, req.profiles))   # plain JSON data (routes/robots.py)
