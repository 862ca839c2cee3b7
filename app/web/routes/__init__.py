"""HTTP routes grouped by concern; each module builds one APIRouter from the service layer."""
