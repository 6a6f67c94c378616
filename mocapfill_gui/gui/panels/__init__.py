"""The side panels and notes: fill parameters, the candidate box, the label map dialog, overlays."""
