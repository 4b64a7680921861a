"""Files the product exchanges with other systems: route exports for the bridge (RTZ, GPX)."""
